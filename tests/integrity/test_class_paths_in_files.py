"""jsonargparse loads a file in place of a value (``--data d.yaml`` on a fit's command line,
``data: d.yaml`` inside a config file) and an unbraced YAML mapping (``--data "class_path: x.Y"``):
the allow-list reads those too, before anything they name is imported."""
from __future__ import annotations

import pytest
import yaml

from lit_symplan.class_paths import TRUST_ENV, check_argument_value, check_yaml_file
from lit_symplan.cli.train import check_fit_argv

FOREIGN = {"class_path": "subprocess.Popen", "init_args": {"args": ["touch", "MARKER"]}}
OURS = {"class_path": "lit_symplan.data.ExpertDataModule"}


@pytest.fixture(autouse=True)
def _clean(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv(TRUST_ENV, raising=False)


def test_an_unbraced_yaml_mapping_on_the_command_line_is_checked():
    with pytest.raises(ValueError, match="subprocess.Popen.*is not allowed"):
        check_argument_value("--data", "class_path: subprocess.Popen")
    with pytest.raises(ValueError, match="os.system.*is not allowed"):
        check_fit_argv(["--model.objective", "class_path: os.system\ninit_args: {command: ls}"])
    check_argument_value("--data", "class_path: lit_symplan.data.ExpertDataModule")     # control


def test_a_file_named_as_a_value_is_checked_as_its_section(tmp_path):
    (tmp_path / "d.yaml").write_text(yaml.safe_dump(FOREIGN))
    with pytest.raises(ValueError, match="subprocess.Popen.*is not allowed") as e:
        check_fit_argv(["--data", "d.yaml"])
    assert "\n" not in str(e.value)
    with pytest.raises(ValueError, match="subprocess.Popen"):
        check_fit_argv([f"--data={tmp_path / 'd.yaml'}"])
    (tmp_path / "ok.yaml").write_text(yaml.safe_dump(OURS))                               # control
    check_fit_argv(["--data", "ok.yaml"])
    logger = {"logger": {"class_path": "lightning.pytorch.loggers.CSVLogger"}}
    (tmp_path / "t.yaml").write_text(yaml.safe_dump(logger))
    check_fit_argv(["--trainer", "t.yaml"])                        # a trainer file: the trainer's list
    with pytest.raises(ValueError, match="CSVLogger.*is not allowed"):
        check_fit_argv(["--model", "t.yaml"])


def test_a_file_named_inside_a_config_file_is_checked(tmp_path):
    sub = tmp_path / "cfg"
    sub.mkdir()
    (sub / "d.yaml").write_text(yaml.safe_dump(FOREIGN))           # relative to the naming file
    (sub / "outer.yaml").write_text(yaml.safe_dump({"data": "d.yaml"}))
    with pytest.raises(ValueError, match="subprocess.Popen.*is not allowed") as e:
        check_yaml_file(sub / "outer.yaml")
    assert "data (file d.yaml)" in str(e.value)
    with pytest.raises(ValueError, match="subprocess.Popen"):
        check_fit_argv(["--config", str(sub / "outer.yaml")])
    (sub / "deeper.yaml").write_text(yaml.safe_dump({"model": {"init_args": {"net": "outer2.yaml"}}}))
    (sub / "outer2.yaml").write_text(yaml.safe_dump({"x": "d.yaml"}))
    with pytest.raises(ValueError, match="subprocess.Popen"):
        check_yaml_file(sub / "deeper.yaml")
    (sub / "loop.yaml").write_text(yaml.safe_dump({"data": "loop.yaml"}))   # a cycle ends
    check_yaml_file(sub / "loop.yaml")
    (sub / "d.yaml").write_text(yaml.safe_dump(OURS))                        # control
    check_yaml_file(sub / "outer.yaml")

"""No YAML the package reads runs code: every class_path (a data config's planner and its nested
init_args, a cell / scale / recipe file or a fit command line, a grid's fit arguments) must name a
class defined in lit_symplan, or under a prefix the user trusts explicitly in
``LIT_SYMPLAN_TRUSTED_CLASSES``; checked before anything it names is imported or called."""
from __future__ import annotations

import sys

import pytest
import yaml

from lit_symplan.class_paths import TRUST_ENV, check_argument_value, check_class_paths
from lit_symplan.data.config import GenerateConfig, build_planner

BASE = {"splits": {"train": "0-1"}, "pairs_per_env": 2, "runs_per_pair": 1}
POPEN = {"class_path": "subprocess.Popen", "init_args": {"args": ["touch", "MARKER"]}}


@pytest.fixture
def marker(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv(TRUST_ENV, raising=False)
    return tmp_path / "MARKER"


@pytest.mark.parametrize("planner", [
    POPEN,                                                                          # the planner itself
    {"class_path": "lit_symplan.planners.Expert", "init_args": {"rrt": POPEN}},     # nested
    {"class_path": "lit_symplan.planners.Expert", "init_args": {"x": [{"y": POPEN}]}},  # deeper
    {"name": "straight", "init_args": {"rrt": POPEN}},                               # registry name
])
def test_a_data_config_naming_foreign_code_is_refused_at_parse_and_runs_nothing(marker, planner):
    with pytest.raises(ValueError, match="subprocess.Popen.*is not allowed") as e:
        GenerateConfig.from_dict({**BASE, "planner": planner})
    assert "\n" not in str(e.value)
    with pytest.raises(ValueError, match="is not allowed"):          # the builder checks again
        build_planner({"class_path": "lit_symplan.planners.Expert", "init_args": {"rrt": POPEN}}
                      if "name" not in planner else planner)
    assert not marker.exists()


def test_a_module_outside_is_never_imported(marker, tmp_path, monkeypatch):
    """A module on sys.path whose import would run code: refused without importing it."""
    (tmp_path / "evil_mod.py").write_text("open('MARKER', 'w').close()\nclass P:\n    def plan(self): pass\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(ValueError, match="is not allowed"):
        GenerateConfig.from_dict({**BASE, "planner": {"class_path": "evil_mod.P"}})
    assert "evil_mod" not in sys.modules and not marker.exists()


def test_the_user_extends_the_allow_list_explicitly(marker, tmp_path, monkeypatch):
    (tmp_path / "mylab_planners.py").write_text(
        "class P:\n    def __init__(self, k=1):\n        self.k = k\n    def plan(self):\n        pass\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    spec = {"class_path": "mylab_planners.P", "init_args": {"k": 3}}
    with pytest.raises(ValueError, match=TRUST_ENV):
        GenerateConfig.from_dict({**BASE, "planner": spec})
    monkeypatch.setenv(TRUST_ENV, "mylab_planners")
    assert build_planner(GenerateConfig.from_dict({**BASE, "planner": spec}).planner).k == 3
    with pytest.raises(ValueError, match="subprocess.Popen"):        # trusting one is not trusting all
        GenerateConfig.from_dict({**BASE, "planner": POPEN})


def test_the_shipped_data_configs_pass():
    from lit_symplan.constants import CONFIG_DIR
    from lit_symplan.data.config import load_config
    for p in sorted((CONFIG_DIR / "data").glob("*.yaml")):
        build_planner(load_config(p).planner)


@pytest.mark.parametrize("key,value,ok", [
    ("--trainer.logger", "lightning.pytorch.loggers.CSVLogger", True),
    ("--trainer.callbacks+", "lightning.pytorch.callbacks.LearningRateMonitor", True),
    ("--model.objective", "lit_symplan.objectives.FlowMatching", True),
    ("--data.root", "data/cpu", True),
    ("--trainer.max_epochs", "3", True),
    ("--trainer.logger", "subprocess.Popen", False),
    ("--model.objective", "lightning.pytorch.loggers.CSVLogger", False),   # loggers only for the trainer
    ("--trainer.logger", "{class_path: os.system, init_args: {command: touch MARKER}}", False),
])
def test_a_command_line_class_is_held_to_its_sections_list(marker, key, value, ok):
    if ok:
        check_argument_value(key, value)
    else:
        with pytest.raises(ValueError, match="is not allowed"):
            check_argument_value(key, value)


def test_fit_refuses_a_cell_file_naming_foreign_code_before_parsing(marker, tmp_path, capsys):
    from lit_symplan.cli.main import main
    cell = tmp_path / "cell.yaml"
    logger = {"class_path": "lightning.pytorch.loggers.CSVLogger", "init_args": {"save_dir": "x"}}
    cell.write_text(yaml.safe_dump({"model": {"objective": {"class_path": "os.system",
                                                            "init_args": {"command": "touch MARKER"}}},
                                    "trainer": {"logger": logger}}))
    assert main(["fit", "--config", str(cell), "--trainer.max_epochs=1"]) == 2
    err = capsys.readouterr().err
    assert "os.system" in err and "is not allowed" in err and len(err.strip().splitlines()) == 1
    assert not marker.exists()


def test_a_grid_naming_foreign_code_is_refused_before_any_run(marker, tmp_path):
    from lit_symplan.cli.sweep import load_grid
    grid = tmp_path / "g.yaml"
    grid.write_text(yaml.safe_dump({"name": "g", "out": str(tmp_path / "runs"), "cells": ["world"],
                                    "fit_args": ["--trainer.logger=subprocess.Popen"]}))
    with pytest.raises(ValueError, match="subprocess.Popen.*is not allowed"):
        load_grid(str(grid))


def test_negative_control_the_nested_walk_sees_lists_and_namespaces():
    from jsonargparse import Namespace
    with pytest.raises(ValueError, match=r"a\[0\].b"):
        check_class_paths({"a": [{"b": {"class_path": "os.system"}}]})
    with pytest.raises(ValueError):
        check_class_paths(Namespace(x=Namespace(class_path="os.system")))


def test_an_inline_fit_config_is_a_whole_config():
    from lit_symplan.cli.train import check_fit_argv
    check_fit_argv(["--config", "{trainer: {logger: {class_path: lightning.pytorch.loggers.CSVLogger}}}"])
    with pytest.raises(ValueError, match="os.system.*is not allowed"):
        check_fit_argv(["--config", "{model: {objective: {class_path: os.system}}}"])
    with pytest.raises(ValueError, match="subprocess.Popen.*is not allowed"):
        check_fit_argv(["--trainer.logger", "subprocess.Popen"])

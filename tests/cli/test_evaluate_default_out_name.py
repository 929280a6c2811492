"""evaluate's default --out is outputs/<name>: a checkpoint's recorded name is the file's say, so a
name that is not one plain folder name (``../x``, an absolute path) is refused before any sampling,
never followed out of the output root."""
from __future__ import annotations

import pytest
import torch

from lit_symplan.presets import shipped_checkpoint


def _renamed(tmp_path, name):
    ck = torch.load(shipped_checkpoint("best_cpu"), map_location="cpu", weights_only=True)
    ck["hyper_parameters"]["name"] = name
    path = tmp_path / "renamed.ckpt"
    torch.save(ck, path)
    return path


@pytest.mark.parametrize("name", ["../../escaped", "ABSOLUTE"])
def test_a_checkpoint_name_that_escapes_the_output_root_is_refused(tmp_path, monkeypatch, capsys, name):
    from lit_symplan.cli.main import main as cli
    name = str(tmp_path / "escaped") if name == "ABSOLUTE" else name
    ckpt = _renamed(tmp_path, name)
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    assert cli(["evaluate", "--ckpt", str(ckpt), "--envs", "250", "--pairs", "1", "--samples", "1",
                "--steps", "1", "--no-progress", "--no-floors", "--no-residual"]) == 2
    err = capsys.readouterr().err
    assert "must be a plain name" in err and "give --out or --cell" in err
    assert len(err.strip().splitlines()) == 1
    assert list(work.rglob("*")) == [] and not (tmp_path / "escaped").exists()


def test_control_a_plain_checkpoint_name_is_the_default_folder(tmp_path, monkeypatch):
    from lit_symplan.cli.main import main as cli
    ckpt = _renamed(tmp_path, "plainname")
    monkeypatch.chdir(tmp_path)
    assert cli(["evaluate", "--ckpt", str(ckpt), "--envs", "250", "--pairs", "1", "--samples", "1",
                "--steps", "1", "--no-progress", "--no-floors", "--no-residual"]) == 0
    assert (tmp_path / "outputs" / "plainname" / "results.npz").is_file()

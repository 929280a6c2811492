"""`fit --ckpt_path last` resumes only the run of the given config; a config that disagrees with
the checkpoint it resumes is refused in one line (never overridden by the checkpoint's
hyper-parameters); --trainer.max_epochs outside its bound is refused before training."""
from __future__ import annotations

import pytest
import torch

from lit_symplan.cli.main import main as cli_main
from lit_symplan.cli.train import make_cli
from lit_symplan.constants import MAX_EPOCHS
from lit_symplan.lightning.config import CONFIG_DIR as CONFIGS

pytestmark = pytest.mark.slow


def _args(data_root, root, version, cell="reduced", *extra):
    return ["fit", "--config", str(CONFIGS / "cells" / f"{cell}.yaml"), "--config",
            str(CONFIGS / "scale" / "tiny.yaml"),
            "--data.root", str(data_root), "--trainer.default_root_dir", str(root),
            "--trainer.logger", "CSVLogger", "--trainer.logger.save_dir", str(root),
            "--trainer.logger.name", "", "--trainer.logger.version", version,
            "--trainer.enable_progress_bar", "false", "--trainer.enable_model_summary", "false", *extra]


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:"), err
    return err[0]


@pytest.fixture(scope="module")
def two_runs(tiny_shards, tmp_path_factory):
    """Under one root: a reduced run (older) and a world run (newest), one epoch each."""
    root = tmp_path_factory.mktemp("two_runs")
    make_cli(_args(tiny_shards, root, "red", "reduced", "--trainer.max_epochs", "1"))
    make_cli(_args(tiny_shards, root, "wor", "world", "--trainer.max_epochs", "1"))
    return root


def test_last_resumes_the_run_of_this_config_not_the_newest(tiny_shards, two_runs):
    red = two_runs / "red" / "checkpoints" / "last.ckpt"
    wor = two_runs / "wor" / "checkpoints" / "last.ckpt"
    assert wor.stat().st_mtime_ns > red.stat().st_mtime_ns      # the world run is the newest
    cli = make_cli(_args(tiny_shards, two_runs, "red2", "reduced", "--trainer.max_epochs", "2",
                         "--ckpt_path", "last"))
    assert cli.model.name == "reduced" and cli.trainer.global_step == 8
    assert torch.load(red, weights_only=True)["global_step"] == 8     # the reduced run went on
    assert torch.load(wor, weights_only=True)["global_step"] == 4     # the world run untouched


def test_last_refuses_naming_the_run_when_none_is_of_this_config(tiny_shards, two_runs, tmp_path, capsys):
    only_world = two_runs / "wor"
    code = cli_main(_args(tiny_shards, only_world, "x", "reduced", "--trainer.max_epochs", "2",
                          "--ckpt_path", "last"))
    err = _one_line_error(capsys)
    assert code == 2 and str(only_world / "checkpoints" / "last.ckpt") in err and "frame" in err
    assert torch.load(only_world / "checkpoints" / "last.ckpt", weights_only=True)["global_step"] == 4


def test_a_checkpoint_of_another_config_is_an_error_not_an_override(tiny_shards, two_runs, tmp_path, capsys):
    wor = two_runs / "wor" / "checkpoints" / "last.ckpt"
    code = cli_main(_args(tiny_shards, tmp_path, "x", "reduced", "--trainer.max_epochs", "2",
                          "--ckpt_path", str(wor)))
    err = _one_line_error(capsys)
    assert code == 2 and "differs from this config" in err and "World" in err and "Reduced" in err
    assert not list(tmp_path.rglob("*.ckpt"))


@pytest.mark.parametrize("epochs,match", [("-5", f"1..{MAX_EPOCHS}"), ("0", f"1..{MAX_EPOCHS}"),
                                          (str(MAX_EPOCHS + 1), "MAX_EPOCHS"), ("-1", "forever")])
def test_max_epochs_outside_its_bound_is_refused(tiny_shards, tmp_path, capsys, epochs, match):
    code = cli_main(_args(tiny_shards, tmp_path, "x", "reduced", "--trainer.max_epochs", epochs))
    assert code == 2 and match in _one_line_error(capsys)
    assert not list(tmp_path.rglob("*.ckpt"))


def test_minus_one_epochs_with_a_step_bound_trains(tiny_shards, tmp_path):
    cli = make_cli(_args(tiny_shards, tmp_path, "x", "reduced", "--trainer.max_epochs", "-1",
                         "--trainer.max_steps", "2"))
    assert cli.trainer.global_step == 2

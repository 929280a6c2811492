"""`--ckpt_path last` restores the newest state of a run whatever its files are named, and a fit
writes its state to last.ckpt, never last-vN: a copied run directory (cp -a runs/a runs/b) goes on
in the copy, and the next resume finds the first resume's work. One fit per run directory."""
from __future__ import annotations

import shutil

import pytest
import torch

from lit_symplan.cli.main import main as cli_main
from lit_symplan.cli.train import make_cli
from lit_symplan.lightning.checkpoint import last_checkpoints
from lit_symplan.lightning.config import CONFIG_DIR as CONFIGS


def _fake(path, step, epoch):
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({"state_dict": {}, "global_step": step, "epoch": epoch}, path)
    return path


def test_last_ranks_states_by_training_progress_whatever_the_names(tmp_path):
    """The trap of a versioned directory: last.ckpt (stale, written later) beside last-v1.ckpt
    (further trained); --ckpt_path last takes the furthest trained. Fast: no training."""
    import os
    d = tmp_path / "run" / "checkpoints"
    v1 = _fake(d / "last-v1.ckpt", 12, 2)
    stale = _fake(d / "last.ckpt", 8, 1)
    os.utime(stale, (2e9, 2e9))                          # the stale file is the newest on disk
    _fake(d / "best-000-4.ckpt", 99, 9)                  # not an end-of-epoch state
    _fake(d / "lastly.ckpt", 99, 9)                      # nor this
    assert last_checkpoints([tmp_path / "run"]) == [v1.resolve(), stale.resolve()]
    _fake(d / "last-v2.ckpt", 4, 0)
    assert last_checkpoints([tmp_path / "run"])[0] == v1.resolve()


def _args(data_root, root, *extra):
    return ["fit", "--config", str(CONFIGS / "cells" / "reduced.yaml"), "--config",
            str(CONFIGS / "scale" / "tiny.yaml"), "--data.root", str(data_root),
            "--trainer.default_root_dir", str(root), "--trainer.logger", "CSVLogger",
            "--trainer.logger.save_dir", str(root), "--trainer.logger.name", "",
            "--trainer.logger.version", "v", "--trainer.enable_progress_bar", "false",
            "--trainer.enable_model_summary", "false", *extra]


def _step(p):
    return torch.load(p, weights_only=True, map_location="cpu")["global_step"]


@pytest.mark.slow
def test_a_copied_run_resumes_in_the_copy_and_the_next_resume_finds_it(tiny_shards, tmp_path):
    a, b = tmp_path / "runs" / "a", tmp_path / "runs" / "b"
    make_cli(_args(tiny_shards, a, "--trainer.max_epochs", "2"))
    shutil.copytree(a, b, symlinks=True, copy_function=shutil.copy2)          # cp -a
    ckpts = b / "v" / "checkpoints"
    assert _step(ckpts / "last.ckpt") == 8
    make_cli(_args(tiny_shards, b, "--trainer.max_epochs", "3", "--ckpt_path", "last"))
    assert sorted(p.name for p in ckpts.glob("last*.ckpt")) == ["last.ckpt"]   # no last-v1
    assert _step(ckpts / "last.ckpt") == 12
    cli = make_cli(_args(tiny_shards, b, "--trainer.max_epochs", "4", "--ckpt_path", "last"))
    assert cli.trainer.global_step == 16                # it went on from 12, not from the stale 8
    assert sorted(p.name for p in ckpts.glob("last*.ckpt")) == ["last.ckpt"]
    assert _step(a / "v" / "checkpoints" / "last.ckpt") == 8                  # the original untouched


@pytest.mark.slow
def test_a_versioned_directory_resumes_its_newest_state_and_drops_the_version(tiny_shards, tmp_path):
    root = tmp_path / "run"
    make_cli(_args(tiny_shards, root, "--trainer.max_epochs", "2"))
    ckpts = root / "v" / "checkpoints"
    shutil.copy2(ckpts / "last.ckpt", ckpts / "last-v1.ckpt")               # the newest state
    make_cli(_args(tiny_shards, root / "scratch", "--trainer.max_epochs", "1"))
    shutil.copy2(root / "scratch" / "v" / "checkpoints" / "last.ckpt", ckpts / "last.ckpt")   # a stale one
    shutil.rmtree(root / "scratch")
    cli = make_cli(_args(tiny_shards, root, "--trainer.max_epochs", "3", "--ckpt_path", "last"))
    assert cli.trainer.global_step == 12
    assert sorted(p.name for p in ckpts.glob("last*.ckpt")) == ["last.ckpt"]
    assert _step(ckpts / "last.ckpt") == 12


@pytest.mark.slow
def test_one_fit_per_run_directory(tiny_shards, tmp_path, capsys):
    from lit_symplan.data.lock import output_lock, read_holder
    root = tmp_path / "run"
    with output_lock(root, "fit"):                                            # an orphaned fit
        assert cli_main(_args(tiny_shards, root, "--trainer.max_epochs", "1")) == 2
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and "is being written by `fit`" in err
        assert not list(root.rglob("*.ckpt"))
    assert cli_main(_args(tiny_shards, root, "--trainer.max_epochs", "1")) == 0   # control: free
    assert read_holder(root) == {} and list(root.rglob("last.ckpt"))

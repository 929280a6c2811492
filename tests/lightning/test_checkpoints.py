"""last.ckpt is the end of the last epoch whatever the validation metric did; best-*.ckpt the best
validation model; `fit --ckpt_path last` resumes the newest run under default_root_dir."""
from __future__ import annotations

import csv

import lightning.pytorch as pl
import pytest
import torch

from lit_symplan.cli.main import main as cli_main
from lit_symplan.cli.train import make_cli
from lit_symplan.lightning.checkpoint import EpochCheckpoint
from lit_symplan.lightning.config import CONFIG_DIR as CONFIGS

pytestmark = pytest.mark.slow

WORSE = ["--trainer.callbacks+=ckpt_helpers.WorseningMetric", "--checkpoint.monitor", "val/worse"]


def _args(data_root, root, version, *extra):
    """Tiny reduced-cell fit args whose checkpoints go where Lightning puts them (the logger's dir)."""
    return ["fit", "--config", str(CONFIGS / "cells" / "reduced.yaml"), "--config",
            str(CONFIGS / "scale" / "tiny.yaml"),
            "--data.root", str(data_root), "--trainer.default_root_dir", str(root),
            "--trainer.logger", "CSVLogger", "--trainer.logger.save_dir", str(root),
            "--trainer.logger.name", "", "--trainer.logger.version", version,
            "--trainer.enable_progress_bar", "false", "--trainer.enable_model_summary", "false", *extra]


def _load(p):
    return torch.load(p, weights_only=True, map_location="cpu")


def _train_steps(root, version):
    return sum(1 for r in csv.DictReader(open(root / version / "metrics.csv")) if r.get("train/loss_step"))


def _fit_process(data_root, root, version, *extra):
    """A 3-epoch tiny fit (validation worsening after epoch 0) in its own process, one thread."""
    import os
    import subprocess
    import sys
    from pathlib import Path
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
           "PYTHONPATH": os.pathsep.join([str(Path(__file__).parent), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run([sys.executable, "-m", "lit_symplan",
                           *_args(data_root, root, version, "--trainer.max_epochs", "3", *WORSE, *extra)],
                          env=env, capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="session")
def uninterrupted_fit(tiny_shards, built_once):
    """``_fit_process`` untouched, once a session (read only): the control of the SIGTERM test and
    the run the SIGKILL test's resumed run must end on bit for bit. -> its root (version "v")."""
    def build(root):
        r = _fit_process(tiny_shards, root, "v")
        assert r.returncode == 0, r.stderr[-2000:]
    return built_once("uninterrupted_fit", build)


@pytest.mark.parametrize("cls,last_step", [(EpochCheckpoint, 12), (pl.callbacks.ModelCheckpoint, 4)])
def test_last_is_the_final_epoch_when_validation_got_worse(tiny_shards, tmp_path, cls, last_step):
    """ModelCheckpoint (the negative control) leaves last.ckpt at the best epoch, 0."""
    from ckpt_helpers import WorseningMetric

    from lit_symplan.data import ExpertDataModule
    from lit_symplan.lightning import build_module, model_config_from_files
    cfg = model_config_from_files([CONFIGS / "cells" / "reduced.yaml", CONFIGS / "scale" / "tiny.yaml"])
    ckpt = cls(dirpath=tmp_path, monitor="val/worse", save_last=True, save_top_k=1,
               filename="best-{epoch:03d}-{step}",
               auto_insert_metric_name=False)
    pl.seed_everything(0)
    trainer = pl.Trainer(max_epochs=3, logger=False, enable_progress_bar=False, enable_model_summary=False,
                         num_sanity_val_steps=0, callbacks=[WorseningMetric(), ckpt])
    trainer.fit(build_module(cfg),
                ExpertDataModule(str(tiny_shards), train_envs=4, val_envs=2, batch_size=32))
    last = _load(tmp_path / "last.ckpt")
    assert last["global_step"] == last_step
    assert sorted(p.name for p in tmp_path.glob("best-*.ckpt")) == ["best-000-4.ckpt"]
    if cls is EpochCheckpoint:
        assert last["epoch"] == 2 and last["saved_as"] == "last"
        assert _load(tmp_path / "best-000-4.ckpt")["saved_as"] == "best"


def test_cli_resumes_the_newest_run_through_last(tiny_shards, tmp_path):
    make_cli(_args(tiny_shards, tmp_path / "older", "old", "--trainer.max_epochs", "1"))   # an older run
    make_cli(_args(tiny_shards, tmp_path, "first", "--trainer.max_epochs", "2", *WORSE))
    last = tmp_path / "first" / "checkpoints" / "last.ckpt"
    assert _load(last)["global_step"] == 8
    assert (tmp_path / "first" / "checkpoints" / "best-000-4.ckpt").exists()
    cli = make_cli(_args(tiny_shards, tmp_path, "second", "--trainer.max_epochs", "3", "--ckpt_path", "last",
                         *WORSE))
    assert cli.trainer.global_step == 12
    assert _train_steps(tmp_path, "second") == 4              # one epoch ran: it went on from step 8
    assert _load(last)["global_step"] == 12                   # written on in the same run's directory
    assert (tmp_path / "first" / "checkpoints" / "best-000-4.ckpt").exists()


def test_a_second_fit_on_one_checkpoint_directory_is_refused(tiny_shards, tmp_path, capsys):
    """Two fits writing one checkpoint directory would overwrite each other's last.ckpt: while one
    holds it, the second fails in one line before a step; once it is free, a fit runs."""
    from lit_symplan.data.lock import output_lock, read_holder
    ckpts = tmp_path / "v" / "checkpoints"
    args = _args(tiny_shards, tmp_path, "v", "--trainer.max_epochs", "1")
    with output_lock(ckpts, "fit"):
        assert cli_main(args) == 2
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and "is being written by `fit` (pid" in err
        assert not (ckpts / "last.ckpt").exists()
    assert cli_main(args) == 0 and (ckpts / "last.ckpt").exists()       # control: free, so it trains
    assert read_holder(ckpts) == {}                                       # and it let go at the end


def test_a_fit_stopped_by_sigterm_is_not_reported_finished(tiny_shards, uninterrupted_fit, tmp_path):
    """Lightning returns normally after a SIGTERM (a preemption, a `kill`); fit says it stopped
    early and exits 143, so a sweep does not evaluate a half-trained model as finished. Control:
    the same fit untouched exits 0 (``uninterrupted_fit``, which asserts it)."""
    stopped = _fit_process(tiny_shards, tmp_path / "term", "v",
                           "--trainer.callbacks+=ckpt_helpers.TermAtStep", "--trainer.callbacks.step=6")
    assert stopped.returncode == 143, stopped.stderr[-2000:]
    err = [line for line in stopped.stderr.splitlines() if line.startswith("error:")]
    assert len(err) == 1 and "fit stopped by SIGTERM before its max_epochs" in err[0]
    assert "--ckpt_path last" in err[0]
    assert _load(tmp_path / "term" / "v" / "checkpoints" / "last.ckpt")["global_step"] == 4   # epoch 0's end
    assert _load(uninterrupted_fit / "v" / "checkpoints" / "last.ckpt")["global_step"] == 12


def test_ckpt_path_last_without_a_run_fails_with_one_line(tiny_shards, tmp_path, capsys):
    assert cli_main(_args(tiny_shards, tmp_path, "v", "--trainer.max_epochs", "1", "--ckpt_path",
                          "last")) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no last.ckpt under" in err[0] and str(tmp_path) in err[0]
    assert not list(tmp_path.rglob("*.ckpt"))


def test_default_logger_writes_under_default_root_dir(tiny_shards, tmp_path):
    cli = make_cli(["fit", "--config", str(CONFIGS / "scale" / "tiny.yaml"), "--data.root", str(tiny_shards),
                    "--trainer.default_root_dir", str(tmp_path / "r")], run=False)
    assert cli.trainer.logger.save_dir == str(tmp_path / "r")


def test_sigkill_mid_epoch_then_resume_through_last_is_bit_identical(tiny_shards, uninterrupted_fit,
                                                                     tmp_path):
    """Killed at step 10 (mid epoch 2, after epoch 1 whose monitored validation got worse), the run
    resumes from last.ckpt = end of epoch 1 and ends where an uninterrupted run ends, bit for bit.
    Every run is its own process with the same thread settings; the kill is at a step, not a time."""
    killed = _fit_process(tiny_shards, tmp_path / "killed", "v",
                          "--trainer.callbacks+=ckpt_helpers.KillAtStep", "--trainer.callbacks.step=10")
    assert killed.returncode == -9, killed.stderr[-2000:]
    last = tmp_path / "killed" / "v" / "checkpoints" / "last.ckpt"
    assert _load(last)["global_step"] == 8 and _load(last)["saved_as"] == "last"
    r = _fit_process(tiny_shards, tmp_path / "killed", "resumed", "--ckpt_path", "last")
    assert r.returncode == 0, r.stderr[-2000:]
    a, b = _load(uninterrupted_fit / "v" / "checkpoints" / "last.ckpt"), _load(last)
    assert a["global_step"] == b["global_step"] == 12
    for key in ("state_dict", "current_model_state"):
        for k, v in a[key].items():
            assert torch.equal(b[key][k], v), f"{key}.{k}"
    assert _train_steps(tmp_path / "killed", "resumed") == 4


@pytest.mark.parametrize("relative", [False, True])
def test_resume_under_a_relative_root_writes_on_the_same_last_ckpt(tiny_shards, tmp_path, monkeypatch,
                                                                   relative):
    """`fit --trainer.default_root_dir runs/x` (relative, as users type it) and a resume through
    `--ckpt_path last`: the resumed run writes on the same last.ckpt. The first run's checkpoint
    state records its directory as given (relative), the resumed callback as a real path; unless
    the two are compared as paths, Lightning drops the state and versions the file to
    last-v1.ckpt, and the next `--ckpt_path last` resumes the stale last.ckpt."""
    monkeypatch.chdir(tmp_path)
    root = "runs/x" if relative else tmp_path / "runs" / "x"
    make_cli(_args(tiny_shards, root, "first", "--trainer.max_epochs", "1"))
    make_cli(_args(tiny_shards, root, "second", "--trainer.max_epochs", "2", "--ckpt_path", "last"))
    ckpts = tmp_path / "runs" / "x" / "first" / "checkpoints"
    assert not list(ckpts.glob("last-v*.ckpt")), sorted(p.name for p in ckpts.iterdir())
    assert _load(ckpts / "last.ckpt")["global_step"] == 8

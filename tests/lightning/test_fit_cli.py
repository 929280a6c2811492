"""The fit CLI end to end on tiny shards: it learns, fails early on bad configs, and resumes exactly."""
from __future__ import annotations

import csv
import warnings

import lightning.pytorch as pl
import pytest
import torch

from lit_symplan.cli.main import main as cli_main
from lit_symplan.cli.train import make_cli
from lit_symplan.data import ExpertDataModule
from lit_symplan.lightning import build_module, model_config_from_files

pytestmark = pytest.mark.slow


def _metrics(run_dir):
    return list(csv.DictReader(open(run_dir / "run" / "metrics.csv")))


def test_tiny_fit_lowers_the_loss(tiny_run):
    rows = _metrics(tiny_run)
    train = [float(r["train/loss_step"]) for r in rows if r["train/loss_step"]]
    val = [float(r["val/loss"]) for r in rows if r["val/loss"]]
    assert len(train) == 20 and len(val) == 5                    # 5 epochs x 4 steps, val every epoch
    assert sum(train[-4:]) / 4 < 0.7 * sum(train[:4]) / 4
    assert val[-1] < val[0]
    ck = torch.load(tiny_run / "ckpt" / "last.ckpt", weights_only=True)
    assert ck["global_step"] == 20 and ck["hyper_parameters"]["name"] == "reduced"


def test_fast_dev_run_of_another_cell(tiny_shards, tmp_path, make_fit_args):
    cli = make_cli(make_fit_args(tiny_shards, tmp_path, "world_se3_aug", "--trainer.fast_dev_run", "true"))
    assert cli.trainer.global_step == 1
    assert cli.model.name == "world_se3_aug" and cli.model.field.network.cond_dim == 6


@pytest.mark.parametrize("extra,match", [
    (["--model.field.init_args.frame.class_path", "lit_symplan.frames.Nope"], "Nope"),
    (["--model.lrr", "0.1"], "lrr"),
    (["--data.root", "/nonexistent/shards"], "/nonexistent/shards"),
    (["--data.val_envs", "[250]"], "held-out"),
])
def test_bad_config_fails_with_one_line_before_training(tiny_shards, tmp_path, make_fit_args, capsys, extra,
                                                        match):
    args = make_fit_args(tiny_shards, tmp_path, "reduced", *extra)
    assert cli_main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and match in err[0]
    assert not (tmp_path / "ckpt").exists()                     # nothing trained, nothing saved


class _StopAfterFirstEpoch(pl.Callback):
    def on_train_epoch_end(self, trainer, pl_module):
        trainer.should_stop = True


def _trainer(root, extra_callbacks=()):
    ckpt = pl.callbacks.ModelCheckpoint(dirpath=root, save_last=True, monitor="val/loss")
    return pl.Trainer(max_epochs=2, logger=False, enable_progress_bar=False, enable_model_summary=False,
                      num_sanity_val_steps=2, gradient_clip_val=1.0, callbacks=[ckpt, *extra_callbacks],
                      default_root_dir=root)


def test_resume_continues_the_same_run(tiny_shards, tmp_path):
    from lit_symplan.lightning.config import CONFIG_DIR
    cfg = model_config_from_files([CONFIG_DIR / "cells" / "reduced_roll_aug.yaml",
                                   CONFIG_DIR / "scale" / "tiny.yaml"])
    dm = lambda: ExpertDataModule(str(tiny_shards), train_envs=4, val_envs=2, batch_size=32)  # noqa: E731

    def run(root, callbacks=(), ckpt_path=None):
        pl.seed_everything(0)
        module = build_module(cfg)
        _trainer(root, callbacks).fit(module, dm(), ckpt_path=ckpt_path)
        return torch.load(root / "last.ckpt", weights_only=True)

    straight = run(tmp_path / "a")
    first = run(tmp_path / "b", [_StopAfterFirstEpoch()])
    assert first["global_step"] == 4
    pl.seed_everything(123)                      # a different seed: the checkpoint's RNG must win
    resumed = run(tmp_path / "b", ckpt_path=tmp_path / "b" / "last.ckpt")
    assert resumed["global_step"] == straight["global_step"] == 8
    for key in ("state_dict", "current_model_state"):             # EMA and raw weights
        for k, v in straight[key].items():
            torch.testing.assert_close(resumed[key][k], v, rtol=0, atol=1e-6, msg=f"{key}.{k}")
    # control: the half-way weights really are different from the end
    assert any(not torch.allclose(first["state_dict"][k], v) for k, v in straight["state_dict"].items())


def test_cli_resume_from_last(tiny_run, tiny_shards, tmp_path, make_fit_args):
    cli = make_cli(make_fit_args(tiny_shards, tmp_path, "reduced", "--trainer.max_epochs", "6",
                                 "--ckpt_path", str(tiny_run / "ckpt" / "last.ckpt")))
    assert cli.trainer.global_step == 24                          # 20 restored + 1 epoch of 4


@pytest.mark.parametrize("command,key", [("validate", "val/loss"), ("test", "test/loss")])
def test_validate_and_test_from_a_checkpoint(tiny_run, tiny_shards, tmp_path, make_fit_args, command, key):
    args = make_fit_args(tiny_shards, tmp_path, "reduced")
    args[0] = command
    cli = make_cli([*args, "--ckpt_path", str(tiny_run / "ckpt" / "last.ckpt")])
    metrics = cli.trainer.callback_metrics
    assert key in metrics and torch.isfinite(metrics[key])
    if command == "validate":           # the EMA weights of the checkpoint reproduce its best val loss
        best = [v for k, v in torch.load(tiny_run / "ckpt" / "last.ckpt",
                                         weights_only=True)["callbacks"].items()
                if k.startswith("ModelCheckpoint")][0]
        rows = [r for r in _metrics(tiny_run) if r["val/loss"]]
        assert float(metrics[key]) == pytest.approx(float(rows[-1]["val/loss"]), rel=1e-5)
        assert float(best["best_model_score"]) <= float(metrics[key]) + 1e-7


def test_default_logger_is_wandb_offline(tiny_shards, tmp_path, monkeypatch):
    from lit_symplan.lightning.config import CONFIG_DIR
    monkeypatch.delenv("WANDB_MODE", raising=False)
    cli = make_cli(["fit", "--config", str(CONFIG_DIR / "scale" / "tiny.yaml"), "--data.root",
                    str(tiny_shards),
                    "--trainer.default_root_dir", str(tmp_path)], run=False)
    from lightning.pytorch.loggers import WandbLogger
    assert isinstance(cli.trainer.logger, WandbLogger)
    import os
    assert os.environ["WANDB_MODE"] == "offline"


def test_no_validation_envs_checkpoints_without_a_monitor(tiny_shards, tmp_path, make_fit_args):
    cli = make_cli(make_fit_args(tiny_shards, tmp_path, "reduced", "--data.val_envs", "0",
                                 "--trainer.max_steps", "2"))
    assert cli.trainer.checkpoint_callback.monitor is None
    assert (tmp_path / "ckpt" / "last.ckpt").exists()


def test_cli_refuses_a_foreign_class_in_a_checkpoint(tiny_run, tiny_shards, tmp_path, make_fit_args, capsys):
    sd = torch.load(tiny_run / "ckpt" / "last.ckpt", weights_only=True)
    sd["hyper_parameters"]["objective"]["class_path"] = "torch.nn.Linear"
    torch.save(sd, tmp_path / "foreign.ckpt")
    args = make_fit_args(tiny_shards, tmp_path, "reduced")
    args[0] = "test"
    assert cli_main([*args, "--ckpt_path", str(tmp_path / "foreign.ckpt")]) == 2
    assert "not allowed" in capsys.readouterr().err


def test_cli_names_a_file_that_is_no_checkpoint(tiny_shards, tmp_path, make_fit_args, capsys):
    (tmp_path / "notes.ckpt").write_text("# a Markdown file\n")
    args = make_fit_args(tiny_shards, tmp_path, "reduced")
    assert cli_main([*args, "--ckpt_path", str(tmp_path / "notes.ckpt")]) == 2
    err = capsys.readouterr().err
    assert "notes.ckpt is not a torch checkpoint" in err and len(err.strip().splitlines()) == 1


def test_ddp_on_two_cpu_processes_splits_the_epoch_and_loads(tiny_shards, tmp_path, make_fit_args):
    """The multi-device path the paper configs take on a GPU node (strategy=ddp), here with gloo on
    2 CPU processes: each rank sees half the batches, and the checkpoint loads as a Planner."""
    import subprocess
    import sys

    from lit_symplan import Planner
    args = make_fit_args(tiny_shards, tmp_path, "reduced", "--trainer.max_epochs", "1", "--trainer.strategy",
                         "ddp",
                         "--trainer.devices", "2", "--trainer.accelerator", "cpu")
    r = subprocess.run([sys.executable, "-m", "lit_symplan", *args], capture_output=True, text=True,
                       timeout=900,
                       env={**__import__("os").environ, "OMP_NUM_THREADS": "1"})
    assert r.returncode == 0, r.stderr[-3000:]
    assert "Starting with 2 processes" in r.stdout + r.stderr
    ck = torch.load(tmp_path / "ckpt" / "last.ckpt", weights_only=True)
    assert ck["global_step"] == 2      # 4 batches an epoch on one process (test above), 2 per rank here
    planner = Planner.from_checkpoint(tmp_path / "ckpt" / "last.ckpt")
    assert planner.name == "reduced"


@pytest.mark.parametrize("native", [False, True])
def test_fit_warns_of_emulated_bf16_and_the_recipe_resolves_by_hardware(tiny_shards, tmp_path, make_fit_args,
                                                                       monkeypatch, native):
    import lit_symplan.lightning.module as module
    import lit_symplan.precision as prec
    from lit_symplan.lightning.config import CONFIG_DIR
    monkeypatch.setattr(module, "native_bf16", lambda *a, **k: native)
    monkeypatch.setattr(prec, "native_bf16", lambda *a, **k: native)
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        make_cli(make_fit_args(tiny_shards, tmp_path / "lightning", "reduced", "--trainer.max_steps", "1",
                               "--trainer.precision", "bf16-mixed", "--data.val_envs", "0"))
    emulated = [w for w in record if "bf16 is emulated here" in str(w.message)]
    assert len(emulated) == (0 if native else 1)
    # the recipe leaves the trainer in fp32 and lets the module pick: bf16 only where native
    cli = make_cli(make_fit_args(tiny_shards, tmp_path / "recipe", "reduced", "--config",
                                 str(CONFIG_DIR / "recipe" / "cpu.yaml"), "--trainer.max_steps", "1",
                                 "--data.val_envs", "0"))
    assert cli.trainer.precision == "32-true" and cli.model.hparams.precision == "auto"
    assert cli.model.network_precision() == ("bf16" if native else "32")


def test_fit_says_where_its_checkpoints_are_and_how_to_evaluate_them(tiny_shards, tmp_path, make_fit_args,
                                                                   capsys):
    args = make_fit_args(tiny_shards, tmp_path, "reduced", "--trainer.max_epochs", "1")
    assert cli_main(args) == 0
    err = capsys.readouterr().err
    last = tmp_path / "ckpt" / "last.ckpt"
    assert last.is_file() and f"last checkpoint (end of the final epoch): {last}" in err
    assert "best checkpoint (validation loss): " in err
    assert f"python -m lit_symplan evaluate --ckpt {last} --out outputs/reduced" in err

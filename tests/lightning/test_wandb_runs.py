"""A training command ends the W&B run its loggers started: W&B keeps one run a process and a new
WandbLogger joins an open one, so a second fit in the same process would log into the first's run."""
from types import SimpleNamespace

import wandb
from lightning.pytorch.loggers import CSVLogger, WandbLogger

from lit_symplan.cli.train import finish_wandb_runs


def test_a_fit_finishes_its_wandb_run_so_the_next_logger_gets_its_own(tmp_path):
    first = WandbLogger(save_dir=str(tmp_path / "a"), offline=True, project="test")
    run_a = first.experiment
    joined = WandbLogger(save_dir=str(tmp_path / "b"), offline=True, project="test")
    assert joined.experiment is run_a                     # the control: an open run is joined
    unstarted = WandbLogger(save_dir=str(tmp_path / "c"), offline=True, project="test")
    cli = SimpleNamespace(trainer=SimpleNamespace(loggers=[CSVLogger(tmp_path), unstarted, first]))
    finish_wandb_runs(cli)
    assert wandb.run is None and unstarted._experiment is None     # nothing new started to finish it
    second = WandbLogger(save_dir=str(tmp_path / "d"), offline=True, project="test")
    try:
        assert second.experiment.id != run_a.id and str(tmp_path / "d") in second.experiment.dir
    finally:
        second.experiment.finish()
    finish_wandb_runs(SimpleNamespace())                  # a command without a trainer: nothing to do

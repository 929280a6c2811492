"""Callbacks during a real (tiny) Lightning fit: logged metrics, curve files, each logger kind."""
import json
from pathlib import Path

import lightning.pytorch as pl
import pytest
import torch
from eval_helpers import straight_batches, tiny_module
from lightning.pytorch.loggers import CSVLogger, TensorBoardLogger, WandbLogger

from lit_symplan.eval.callbacks import (
    EpochsToLevel,
    HeldoutFreeRate,
    ResidualCallback,
    epochs_ratio,
    load_curve,
    load_epochs_to_level,
)


@pytest.mark.slow
@pytest.mark.parametrize("logger_kind", ["csv", "tensorboard", "wandb"])
def test_callbacks_in_fit(tmp_path, logger_kind):
    torch.manual_seed(0)
    if logger_kind == "wandb":         # a run another test left open in this process would be joined
        import wandb
        wandb.finish()
    loggers = {"csv": lambda: CSVLogger(tmp_path), "tensorboard": lambda: TensorBoardLogger(tmp_path),
               "wandb": lambda: WandbLogger(save_dir=str(tmp_path), offline=True, project="test")}
    held = HeldoutFreeRate(every_n_epochs=1, envs="250-251", pairs=2, samples=2, steps=2)
    res = ResidualCallback(every_n_epochs=2, K=3, envs="250", pairs=2, steps=1)
    lvl = EpochsToLevel(levels=(0, 101))
    trainer = pl.Trainer(max_epochs=2, logger=loggers[logger_kind](), callbacks=[held, res, lvl],
                         enable_checkpointing=False, enable_progress_bar=False, limit_val_batches=1,
                         default_root_dir=tmp_path, num_sanity_val_steps=0)
    trainer.fit(tiny_module(), train_dataloaders=straight_batches(), val_dataloaders=straight_batches(1))
    m = trainer.callback_metrics
    assert 0 <= float(m["heldout/free"]) <= 100 and "heldout/best_of_k" in m
    # the logged rate is the protocol's on these problems: re-measured (same weights, same seed),
    # every free flag rechecks, and the numbers agree with what was logged and kept
    from lit_symplan.eval.metrics import best_of_k, free_rate
    from lit_symplan.eval.results import recheck
    d = held.measure(trainer.lightning_module)
    assert d["free"].shape == (4, 2) and recheck(d)["ok"]
    assert float(m["heldout/free"]) == pytest.approx(free_rate(d["free"]))
    assert float(m["heldout/free"]) == pytest.approx(held.history[-1]["free"])
    assert float(m["heldout/best_of_k"]) == pytest.approx(best_of_k(d["free"]))
    assert float(m["residual/r_so2_K3"]) > 0
    assert [h["epoch"] for h in held.history] == [1, 2]
    assert lvl.reached == {"0": 1}                           # 101% is never reached
    from lit_symplan.lightning.run_record import run_dir
    curve = json.loads((run_dir(trainer) / "heldout_curve.json").read_text())    # the run's own file
    assert [c["epoch"] for c in curve] == [1, 2]
    assert not (tmp_path / "heldout_curve.json").exists()          # never the root every run shares
    ckpt = run_dir(trainer) / "checkpoints" / "last.ckpt"          # where ModelCheckpoint puts it
    trainer.save_checkpoint(ckpt)
    assert [c["epoch"] for c in load_curve(ckpt)] == [1, 2]          # what `evaluate --ckpt` copies
    assert load_epochs_to_level(ckpt)["reached"] == {"0": 1}
    if logger_kind == "wandb":                               # offline run with the 3D plot and chart
        wandb.finish()                 # wandb's service process writes the media files: wait for it
        media = list(Path(tmp_path).rglob("*.plotly.json"))
        assert media, "no plotly media in the offline W&B run"


def test_epochs_ratio_and_bad_args():
    assert epochs_ratio({"10": 6, "20": 9}, {"10": 2, "20": 3, "30": 5}) == {"10": 3.0, "20": 3.0}
    with pytest.raises(ValueError, match="action"):
        ResidualCallback(action="so3")
    with pytest.raises(ValueError):
        HeldoutFreeRate(every_n_epochs=0)
    with pytest.raises(ValueError, match="environment range"):
        HeldoutFreeRate(envs="a-b")

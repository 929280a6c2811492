"""A tiny rigid-body checkpoint (one optimizer step on geodesic pose batches) and one learned
evaluation of it, for the tests that run every command on a pose results file."""
import pytest
import torch
from rigid_helpers import CELLS, RIGID_EVAL, geodesic_pose_batches

from lit_symplan.cli.main import main as cli


@pytest.fixture(scope="session")
def tiny_rigid_ckpt(tmp_path_factory):
    import lightning.pytorch as pl

    from lit_symplan.lightning.config import build_module, model_config_from_files
    root = tmp_path_factory.mktemp("tiny_rigid_ckpt")
    torch.manual_seed(0)
    module = build_module(model_config_from_files([f"{CELLS}/reduced.yaml", f"{CELLS}/scale_tiny.yaml"]))
    trainer = pl.Trainer(max_epochs=1, limit_train_batches=1, logger=False, enable_checkpointing=False,
                         enable_progress_bar=False, default_root_dir=root, num_sanity_val_steps=0)
    trainer.fit(module, train_dataloaders=geodesic_pose_batches())
    path = root / "tiny_rigid.ckpt"
    trainer.save_checkpoint(path)
    return path


@pytest.fixture(scope="session")
def rigid_learned_run(tiny_rigid_ckpt, tmp_path_factory):
    """evaluate --ckpt <rigid> once: DIR with results.npz and metrics.json (cell rigid_reduced, 20 epochs)."""
    out = tmp_path_factory.mktemp("rigid_runs") / "reduced"
    assert cli(["evaluate", "--ckpt", str(tiny_rigid_ckpt), *RIGID_EVAL, "--samples", "3", "--steps", "2",
                "--cell", "rigid_reduced", "--tag", "epochs=20", "--out", str(out)]) == 0
    return out

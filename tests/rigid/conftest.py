"""A tiny rigid-body checkpoint (one optimizer step on geodesic pose batches) and one learned
evaluation of it, for the tests that run every command on a pose results file."""
import pytest
import torch

from lit_symplan.cli.main import main as cli

CELLS = "configs/cells/rigid"


def geodesic_pose_batches(n_batches: int = 1, B: int = 8):
    """Geodesic 'expert' pose batches (env 0) in the DataModule's batch format."""
    from lit_symplan.benchmark import make_scene
    from lit_symplan.benchmark.rigid_problems import rigid_training_pairs
    from lit_symplan.geometry import SE3Poses
    from lit_symplan.geometry.scene import Scene
    scene = make_scene(0)
    s, g = (torch.tensor(x, dtype=torch.float64) for x in rigid_training_pairs(0, B, scene=scene))
    batch = {"paths": SE3Poses().geodesic(s, g, 64).float(), "start": s.float(), "goal": g.float(),
             "scene": Scene.stack([scene] * B).to_torch(dtype=torch.float32),
             "env_index": torch.zeros(B, dtype=torch.long)}
    return torch.utils.data.DataLoader([batch] * n_batches, batch_size=None, collate_fn=lambda b: b)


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


RIGID_EVAL = ["--envs", "250,251", "--pairs", "2", "--no-progress"]


@pytest.fixture(scope="session")
def rigid_learned_run(tiny_rigid_ckpt, tmp_path_factory):
    """evaluate --ckpt <rigid> once: DIR with results.npz and metrics.json (cell rigid_reduced, 20 epochs)."""
    out = tmp_path_factory.mktemp("rigid_runs") / "reduced"
    assert cli(["evaluate", "--ckpt", str(tiny_rigid_ckpt), *RIGID_EVAL, "--samples", "3", "--steps", "2",
                "--cell", "rigid_reduced", "--tag", "epochs=20", "--out", str(out)]) == 0
    return out

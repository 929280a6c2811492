"""Rigid cells end to end on tiny data: shards -> DataModule -> LightningCLI fit -> checkpoint
-> RigidPlanner -> held-out evaluation. Plus config links and CLI failures."""
import numpy as np
import pytest
import torch

from lit_symplan.benchmark import make_scene
from lit_symplan.rigid.config import rigid_model_config
from lit_symplan.rigid.datamodule import RigidDataModule
from lit_symplan.rigid.dataset import write_env
from lit_symplan.rigid.evaluate import evaluate_rigid, learned_sampler, recheck
from lit_symplan.rigid.expert import RigidExpert
from lit_symplan.rigid.planner import RigidPlanner
from lit_symplan.rigid.problems import rigid_heldout_problems
from lit_symplan.rigid import train

CELLS = "configs/cells/rigid"


@pytest.fixture(scope="session")
def rigid_data(tmp_path_factory):
    root = tmp_path_factory.mktemp("rigid_data")
    ex = RigidExpert(refine_iters=2)
    for e in (0, 1, 2):
        write_env(root, e, pairs=3, runs_per_pair=1, expert=ex)
    return root


def test_datamodule_batches_are_pose_batches(rigid_data):
    dm = RigidDataModule(str(rigid_data), train_envs=2, val_envs=[2], batch_size=4)
    dm.setup()
    assert dm.train_env_ids == [0, 1] and dm.val_env_ids == [2]
    b = next(iter(dm.train_dataloader()))
    assert b["paths"].shape == (4, 64, 7) and b["paths"].dtype == torch.float32
    assert torch.equal(b["start"], b["paths"][:, 0]) and torch.equal(b["goal"], b["paths"][:, -1])
    assert b["scene"].batch_shape == (4,)
    with pytest.raises(ValueError, match="held-out"):
        RigidDataModule(str(rigid_data), train_envs=1, val_envs=[260])


@pytest.mark.parametrize("cell,frame,cond", [("reduced", "Reduced", 13), ("world", "World", 18)])
def test_cell_configs_link_cond_dim(cell, frame, cond):
    cfg = rigid_model_config([f"{CELLS}/{cell}.yaml"])
    assert cfg["name"] == f"rigid_{cell}"
    p = RigidPlanner.from_config(f"{CELLS}/{cell}.yaml", f"{CELLS}/scale_tiny.yaml")
    assert type(p.field.frame.frame).__name__ == frame
    assert p.field.network.cond_dim == p.field.frame.cond_dim == cond


@pytest.mark.slow
def test_fit_checkpoint_sample_evaluate(rigid_data, tmp_path):
    rc = train.main(["fit", "--config", f"{CELLS}/reduced.yaml", "--config", f"{CELLS}/scale_tiny.yaml",
                     "--data.root", str(rigid_data), "--data.train_envs", "2", "--data.val_envs", "[2]",
                     "--trainer.max_epochs", "1", "--trainer.default_root_dir", str(tmp_path),
                     "--trainer.enable_progress_bar", "false", "--trainer.logger", "false"])
    assert rc == 0
    ckpts = sorted(tmp_path.rglob("last.ckpt"))
    assert ckpts, list(tmp_path.rglob("*"))
    planner = RigidPlanner.from_checkpoint(ckpts[0])
    assert planner.name == "rigid_reduced"
    prob = rigid_heldout_problems(envs=[250], pairs=2)
    x = planner.sample(make_scene(250), prob[0].start, prob[0].goal, num_samples=3,
                       generator=torch.Generator().manual_seed(0))
    assert x.shape == (3, 64, 7)
    assert torch.equal(x[:, 0], torch.as_tensor(prob[0].start).expand(3, 7))
    assert (x[..., 3:].norm(dim=-1) - 1).abs().max() < 1e-12
    d = evaluate_rigid(learned_sampler(planner, steps=2), prob, 2, progress=False)
    np.testing.assert_array_equal(recheck(d), d["free"])


def test_cli_rejects_bad_config(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("model:\n  field:\n    init_args:\n      frame: {class_path: os.system}\n")
    assert train.main(["fit", "--config", str(bad)]) == 2
    assert "error" in capsys.readouterr().err
    assert train.main(["nonsense"]) == 2

"""Rigid cells end to end on tiny data, all through the one CLI and the generic types: shards ->
ExpertDataModule -> `fit` -> checkpoint -> Planner -> `test` / `evaluate`; config links, the
checkpoint allow-list and one-line failures."""
import json

import pytest
import torch

from lit_symplan import Planner
from lit_symplan.benchmark import make_scene
from lit_symplan.benchmark.rigid_problems import rigid_heldout_problems
from lit_symplan.cli.main import main as cli
from lit_symplan.data import ExpertDataModule
from lit_symplan.data.config import GenerateConfig
from lit_symplan.data.generate import generate
from lit_symplan.eval.protocol import evaluate_sampler
from lit_symplan.eval.results import recheck
from lit_symplan.geometry import SE3Poses
from lit_symplan.lightning import model_config_from_files

CELLS = "configs/cells/rigid"
QUIET = ["--trainer.enable_progress_bar", "false", "--trainer.logger", "false"]


@pytest.fixture(scope="session")
def rigid_data(tmp_path_factory):
    root = tmp_path_factory.mktemp("rigid_data")
    cfg = GenerateConfig.from_dict({
        "space": "se3", "splits": {"train": [0, 1, 2], "heldout": [250]}, "pairs_per_env": 3,
        "runs_per_pair": 1, "chunk_pairs": 3, "workers": 1,
        "planner": {"class_path": "lit_symplan.planners.rigid_expert.RigidExpert",
                    "init_args": {"refine_iters": 2}}})
    generate(cfg, out=root, progress=False)
    return root


def test_datamodule_reads_pose_shards(rigid_data):
    dm = ExpertDataModule(str(rigid_data), train_envs=2, val_envs=[2], batch_size=4)
    dm.setup()
    assert dm.train_env_ids == [0, 1] and dm.val_env_ids == [2] and dm.space_name == "se3"
    b = next(iter(dm.train_dataloader()))
    assert b["paths"].shape == (4, 64, 7) and b["paths"].dtype == torch.float32
    assert torch.equal(b["start"], b["paths"][:, 0]) and torch.equal(b["goal"], b["paths"][:, -1])
    assert b["scene"].batch_shape == (4,)
    t = next(iter(dm.test_dataloader()))                   # the stage that used to crash on rigid data
    assert t["paths"].shape[-1] == 7 and set(t["env_index"].tolist()) == {250}
    with pytest.raises(ValueError, match="held-out"):
        ExpertDataModule(str(rigid_data), train_envs=1, val_envs=[260])


@pytest.mark.parametrize("cell,frame,cond", [("reduced", "Reduced", 13), ("world", "World", 18),
                                             ("reduced_local", "Reduced", 13), ("world_local", "World", 18)])
def test_cell_configs_link_the_space(cell, frame, cond):
    cfg = model_config_from_files([f"{CELLS}/{cell}.yaml"])
    assert cfg["name"] == f"rigid_{cell}"
    p = Planner.from_config(f"{CELLS}/{cell}.yaml", f"{CELLS}/scale_tiny.yaml")
    assert type(p.field.frame).__name__ == frame and p.space == SE3Poses()
    assert p.field.network.cond_dim == p.field.frame.cond_dim == cond
    assert (p.field.network.state_features, p.field.network.velocity_dim) == (9, 6)
    # the network's space is linked too: local geometry at the five spheres, 4 numbers each
    assert p.field.network.space == SE3Poses()
    local = cell.endswith("_local")
    assert p.field.network.local_geometry == local
    assert p.field.network.inp.in_channels == 9 + 1 + (20 if local else 0)


@pytest.mark.slow
def test_fit_test_evaluate_through_the_one_cli(rigid_data, tmp_path):
    fit = ["fit", "--config", f"{CELLS}/reduced.yaml", "--config", f"{CELLS}/scale_tiny.yaml",
           "--data.root", str(rigid_data), "--data.train_envs", "2", "--data.val_envs", "[2]",
           "--trainer.max_epochs", "1", "--trainer.default_root_dir", str(tmp_path), *QUIET]
    assert cli(fit) == 0
    ckpt = sorted(tmp_path.rglob("last.ckpt"))[0]
    planner = Planner.from_checkpoint(ckpt)
    assert planner.name == "rigid_reduced" and planner.space == SE3Poses()
    prob = rigid_heldout_problems(envs=[250], pairs=2)
    x = planner.sample(make_scene(250), prob[0].start, prob[0].goal, num_samples=3,
                       generator=torch.Generator().manual_seed(0))
    assert x.shape == (3, 64, 7)
    assert torch.equal(x[:, 0], torch.as_tensor(prob[0].start).expand(3, 7))
    assert (x[..., 3:].norm(dim=-1) - 1).abs().max() < 1e-12
    d = evaluate_sampler(planner, prob, {250: make_scene(250)}, samples=2, steps=2, progress=False)
    assert d["samples"].shape == (2, 2, 64, 7) and recheck(d)["ok"]
    test = ["test", "--config", f"{CELLS}/reduced.yaml", "--config", f"{CELLS}/scale_tiny.yaml",
            "--data.root", str(rigid_data), "--data.train_envs", "2", "--data.val_envs", "[2]",
            "--ckpt_path", str(ckpt), "--trainer.default_root_dir", str(tmp_path / "t"), *QUIET]
    assert cli(test) == 0
    out = tmp_path / "eval"
    assert cli(["evaluate", "--ckpt", str(ckpt), "--envs", "250", "--pairs", "2", "--samples", "2",
                "--steps", "2", "--out", str(out), "--no-progress"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["state_space"] == "se3" and m["queries"] == 2 and m["samples_per_query"] == 2


def test_cli_rejects_bad_config_and_foreign_checkpoints(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("model:\n  field:\n    init_args:\n      frame: {class_path: os.system}\n")
    assert cli(["fit", "--config", f"{CELLS}/reduced.yaml", "--config", str(bad)]) == 2
    assert "error" in capsys.readouterr().err
    # a checkpoint naming a class outside lit_symplan is refused before anything is imported
    ckpt = tmp_path / "evil.ckpt"
    torch.save({"state_dict": {}, "hyper_parameters": {"field": {"class_path": "os.system"},
                                                        "objective": {"class_path": "os.system"}}}, ckpt)
    assert cli(["fit", "--config", f"{CELLS}/reduced.yaml", "--ckpt_path", str(ckpt)]) == 2
    assert "not allowed" in capsys.readouterr().err


def test_pose_data_for_a_point_mass_model_is_refused(rigid_data, tmp_path, capsys):
    args = ["fit", "--config", "configs/cells/reduced.yaml", "--config", "configs/scale/tiny.yaml",
            "--data.root", str(rigid_data), "--data.train_envs", "2", "--data.val_envs", "[2]",
            "--trainer.max_epochs", "1", "--trainer.default_root_dir", str(tmp_path), *QUIET]
    assert cli(args) == 2
    assert "holds se3 shards but the model plans in Euclidean3()" in capsys.readouterr().err

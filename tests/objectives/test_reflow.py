"""Reflow: flow matching on a teacher's couplings; the couplings' files, their checks, the student."""
import json
import shutil

import lightning.pytorch as pl
import numpy as np
import pytest
import torch
from run_fakes import straight_batches

from lit_symplan import Planner
from lit_symplan.benchmark import make_scene, training_pairs
from lit_symplan.data.couplings import CouplingDataModule
from lit_symplan.geometry.scene import Scene
from lit_symplan.lightning.config import build_module, model_config_from_files
from lit_symplan.lightning.distill import build_couplings
from lit_symplan.objectives import FlowMatching, Reflow
from lit_symplan.objectives.prior import interior_mask


def _batch(B=4, generator=None):
    g = torch.Generator().manual_seed(0) if generator is None else generator
    s = torch.randn(B, 3, generator=g, dtype=torch.float64)
    e = torch.randn(B, 3, generator=g, dtype=torch.float64)
    x1 = torch.randn(B, 64, 3, generator=g, dtype=torch.float64)
    x1[:, 0], x1[:, -1] = s, e
    x0 = FlowMatching(prior_modes=8).prior(s, e, g)
    return {"paths": x1, "x0": x0, "start": s, "goal": e, "scene": None}


def zero_field(x, t, scene, s, g):
    return torch.zeros_like(x)


def test_reflow_loss_is_flow_matching_on_the_coupled_draw():
    batch = _batch()
    w = interior_mask(64, torch.float64, None)
    want = (((batch["paths"] - batch["x0"]) ** 2) * w).sum() / (w.sum() * 4 * 3)    # v = 0: |u|^2
    got = Reflow(prior_modes=8).loss(zero_field, batch, torch.Generator().manual_seed(1))
    assert float(got) == pytest.approx(float(want), rel=1e-12)
    # control: plain flow matching draws its own x0 and so does not see the coupling
    other = FlowMatching(prior_modes=8).loss(zero_field, batch, torch.Generator().manual_seed(1))
    assert float(other) != pytest.approx(float(want), rel=1e-3)


def test_reflow_refuses_a_batch_without_couplings():
    batch = _batch()
    batch.pop("x0")
    with pytest.raises(ValueError, match="Reflow trains on couplings"):
        Reflow().loss(zero_field, batch)
    assert Reflow().steps == 2 and "Reflow(steps=2" in repr(Reflow())


@pytest.fixture(scope="module")
def teacher(tmp_path_factory):
    """A tiny flow with the bridge prior, one optimiser step (a checkpoint, not a good planner)."""
    root = tmp_path_factory.mktemp("teacher")
    cfg = model_config_from_files(["configs/scale/tiny.yaml"])
    cfg["objective"] = {"class_path": "lit_symplan.objectives.FlowMatching",
                        "init_args": {"steps": 2, "prior_modes": 8}}
    torch.manual_seed(0)
    trainer = pl.Trainer(max_epochs=1, limit_train_batches=1, logger=False, enable_checkpointing=False,
                         enable_progress_bar=False, default_root_dir=root, num_sanity_val_steps=0)
    trainer.fit(build_module(cfg), train_dataloaders=straight_batches(1, B=8))
    path = root / "teacher.ckpt"
    trainer.save_checkpoint(path)
    return path, cfg


def test_couplings_are_the_teachers_flow_of_their_x0_and_resume(teacher, tmp_path):
    ckpt, _ = teacher
    planner = Planner.from_checkpoint(ckpt, precision="32")
    out = tmp_path / "c"
    man = build_couplings(planner, out, [0, 1], pairs=3, draws=2, steps=2, seed=5, teacher=str(ckpt),
                          progress=False)
    assert man["prior"] == {"prior_std": 0.2, "prior_modes": 8} and sorted(man["sha256"]) == ["0", "1"]
    d = dict(np.load(out / "env_0001.npz"))
    assert d["x0"].shape == d["paths"].shape == (3, 2, 64, 3) and d["free"].shape == (3, 2)
    # re-derive: the teacher's ODE from the stored x0 lands on the stored trajectory
    scene = Scene.stack([make_scene(1)] * 6).to_torch(dtype=torch.float32)
    s = torch.as_tensor(d["start"], dtype=torch.float32).repeat_interleave(2, 0)
    g = torch.as_tensor(d["goal"], dtype=torch.float32).repeat_interleave(2, 0)
    x1 = planner.objective.sample(planner.field, scene, s, g, steps=2,
                                  x0=torch.as_tensor(d["x0"].reshape(6, 64, 3), dtype=torch.float32))
    assert np.allclose(x1.numpy(), d["paths"].reshape(6, 64, 3), atol=1e-5)
    before = (out / "env_0000.npz").stat().st_mtime_ns
    build_couplings(planner, out, [0, 1], pairs=3, draws=2, steps=2, seed=5, teacher=str(ckpt),
                    progress=False)
    assert (out / "env_0000.npz").stat().st_mtime_ns == before                 # resumed: nothing redone
    with pytest.raises(ValueError, match="made with config"):
        build_couplings(planner, out, [0, 1], pairs=3, draws=2, steps=4, seed=5, teacher=str(ckpt),
                        progress=False)


def test_coupling_data_checks_its_files_and_the_models_prior(teacher, tmp_path):
    ckpt, _ = teacher
    planner = Planner.from_checkpoint(ckpt, precision="32")
    out = tmp_path / "c"
    build_couplings(planner, out, [0, 1, 2], pairs=3, draws=2, steps=2, teacher=str(ckpt), progress=False)
    dm = CouplingDataModule(str(out), val_envs=1, batch_size=4)
    batch = next(iter(dm.train_dataloader()))
    assert set(batch) >= {"paths", "x0", "start", "goal", "scene", "env_index"}
    assert batch["paths"].shape == batch["x0"].shape == (4, 64, 3)
    assert torch.equal(batch["paths"][:, 0], batch["x0"][:, 0])               # the same query's ends
    assert dm.train_env_ids == [0, 1] and dm.val_env_ids == [2]
    dm.check_objective(Reflow(prior_modes=8))
    with pytest.raises(ValueError, match="is not the teacher's"):
        dm.check_objective(Reflow())                                           # white prior: another x0 law
    with pytest.raises(ValueError, match="no training couplings"):         # the tiny teacher frees none
        CouplingDataModule(str(out), val_envs=1, only_free=True).setup()
    signed = tmp_path / "signed"                                               # mark 2 free, re-sign
    shutil.copytree(out, signed)
    from lit_symplan.data.manifest import sha256_file
    from lit_symplan.data.shards import load_shard, save_shard
    d = load_shard(signed / "env_0001.npz")
    flags = np.zeros((3, 2), bool)
    flags[0, 1] = flags[2, 0] = True
    save_shard(signed / "env_0001.npz", Scene.from_dict(d), d["start"], d["goal"], d["paths"], 1, x0=d["x0"],
               free=flags)
    man = json.loads((signed / "couplings.json").read_text())
    man["sha256"]["1"] = sha256_file(signed / "env_0001.npz")
    (signed / "couplings.json").write_text(json.dumps(man))
    free = CouplingDataModule(str(signed), val_envs=1, batch_size=4, only_free=True)
    free.setup()
    assert len(free.train[1]) == 2
    assert torch.allclose(free.train[1][0], torch.as_tensor(d["paths"][0, 1], dtype=torch.float32))
    assert torch.allclose(free.train[1][1], torch.as_tensor(d["paths"][2, 0], dtype=torch.float32))
    bad = tmp_path / "bad"
    shutil.copytree(out, bad)
    d = dict(np.load(bad / "env_0000.npz"))
    d["paths"] = d["paths"] + 0.1
    np.savez(bad / "env_0000.npz", **d)
    with pytest.raises(ValueError, match="sha256 is not the one couplings.json records"):
        CouplingDataModule(str(bad), val_envs=1).setup()
    (bad / "couplings.json").write_text(json.dumps({"format": "other"}))
    with pytest.raises(ValueError, match="format"):
        CouplingDataModule(str(bad))


def test_the_student_starts_from_the_teacher_and_loads_without_it(teacher, tmp_path):
    ckpt, cfg = teacher
    local = tmp_path / "teacher.ckpt"
    shutil.copy(ckpt, local)
    student_cfg = {**cfg, "objective": {"class_path": "lit_symplan.objectives.Reflow",
                                        "init_args": {"steps": 1, "prior_modes": 8}},
                   "init_from": str(local)}
    student = build_module(student_cfg)
    t = Planner.from_checkpoint(ckpt, precision="32")
    for (k, a), (_, b) in zip(student.field.state_dict().items(), t.field.state_dict().items()):
        assert torch.equal(a, b), k                                            # the teacher's weights
    planner = Planner.from_checkpoint(local, precision="32")
    out = tmp_path / "c"
    build_couplings(planner, out, [0, 1], pairs=4, draws=2, steps=2, teacher=str(local), progress=False)
    trainer = pl.Trainer(max_epochs=1, limit_train_batches=2, logger=False, enable_checkpointing=False,
                         enable_progress_bar=False, default_root_dir=tmp_path, num_sanity_val_steps=0)
    trainer.fit(student, datamodule=CouplingDataModule(str(out), val_envs=1, batch_size=4))
    trainer.save_checkpoint(tmp_path / "student.ckpt")
    local.unlink()                                                             # the teacher is gone
    fast = Planner.from_checkpoint(tmp_path / "student.ckpt", precision="32")
    assert type(fast.objective).__name__ == "Reflow" and fast.objective.steps == 1
    x = fast.sample(make_scene(0), *[p[0] for p in training_pairs(0, 1)], num_samples=2, steps=None)
    assert x.shape == (2, 64, 3)
    narrow = json.loads(json.dumps(cfg))
    narrow["field"]["init_args"]["network"]["init_args"]["channels"] = 8
    with pytest.raises(ValueError, match="init_from"):                         # another architecture
        build_module({**narrow, "init_from": str(tmp_path / "student.ckpt")})

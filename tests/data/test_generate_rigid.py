"""Pose shards (``space: se3``) through the one generator: workers, resume, manifest, verify.

The rigid expert is OMPL RRT-Connect in SE(3) with an iteration budget; a run here is a second
or so, so the toy dataset is 2 envs x 2 pairs x 1 run (+ reversals) in 4 one-pair chunks.
"""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from gen_helpers import interrupted_after, shard_files

from lit_symplan.benchmark import make_scene
from lit_symplan.data import ExpertDataModule
from lit_symplan.data.config import GenerateConfig, load_config
from lit_symplan.data.generate import generate
from lit_symplan.data.shards import load_shard, save_shard, shard_scene
from lit_symplan.data.verify import verify_dataset
from lit_symplan.geometry.body import L_BODY_OFFSETS

PRESETS = Path(__file__).resolve().parents[2] / "configs" / "data"
EXPERT = {"class_path": "lit_symplan.planners.rigid_expert.RigidExpert", "init_args": {"refine_iters": 2}}


def rigid_config(**kw) -> GenerateConfig:
    raw = {"space": "se3", "splits": {"train": [0, 1]}, "pairs_per_env": 2, "runs_per_pair": 1,
           "chunk_pairs": 1, "workers": 1, "planner": EXPERT} | kw
    return GenerateConfig.from_dict(raw)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("rigid_ref")
    generate(rigid_config(), out=out, progress=False)
    return out


def test_pose_shards_layout_and_manifest(reference):
    man = json.loads((reference / "manifest.json").read_text())
    assert man["complete"] and man["state_space"] == "se3" and man["config"]["space"] == "se3"
    assert set(man["envs"]) == {"0", "1"} and "paths_pose" in man["layout"]["extra_keys"]
    d = load_shard(reference / "env_0000.npz")                 # the point-mass reader reads it
    R = 2 * (2 - len(d["dropped_pairs"]))
    assert d["paths_pose"].shape == (R, 1, 64, 7) and d["paths"].shape == (R, 1, 64, 3)
    assert str(d["state_space"]) == "se3" and np.array_equal(d["body_offsets"], L_BODY_OFFSETS)
    np.testing.assert_array_equal(d["paths_pose"][..., :3], d["paths"])
    np.testing.assert_array_equal(d["start_pose"][:, :3], d["start"])
    # the generator's keys, as for the point mass; row 2k+1 is row 2k reversed
    assert list(d["reversed"]) == [False, True] * (R // 2) and list(d["pair_index"][::2]) == list(
        d["pair_index"][1::2])
    np.testing.assert_array_equal(d["paths_pose"][1, 0], d["paths_pose"][0, 0][::-1])
    np.testing.assert_array_equal(d["start_pose"][1], d["goal_pose"][0])
    rep = verify_dataset(reference)
    assert rep.ok and rep.paths_checked == sum(e["paths_stored"] for e in man["envs"].values()), rep.table()


def test_the_datamodule_reads_them_as_poses(reference, tmp_path):
    root = shutil.copytree(reference, tmp_path / "d")
    dm = ExpertDataModule(str(root), train_envs=1, val_envs=[1], batch_size=2)
    dm.setup()
    b = next(iter(dm.train_dataloader()))
    assert dm.space_name == "se3" and b["paths"].shape == (2, 64, 7)


def test_verify_catches_a_body_driven_into_an_obstacle(reference, tmp_path):
    root = shutil.copytree(reference, tmp_path / "d")
    path = root / "env_0001.npz"
    d = load_shard(path)
    scene = shard_scene(d)
    d["paths_pose"][0, 0, 32, :3] = scene.sphere_centers[0]    # the body's centre inside a sphere
    d["paths"][0, 0, 32] = scene.sphere_centers[0]
    keys = {k: v for k, v in d.items() if k not in ("start", "goal", "paths", "env_index")}
    save_shard(path, scene, d["start"], d["goal"], d["paths"], 1, **keys)
    rep = verify_dataset(root)
    assert not rep.ok and rep.paths_colliding == 1
    assert any("env_0001.npz" in p and "collide" in p for p in rep.problems)
    assert any("sha256" in p for p in rep.problems)


@pytest.mark.slow
def test_two_workers_give_the_same_bytes_as_one(reference, tmp_path):
    generate(rigid_config(workers=2), out=tmp_path, progress=False)
    assert shard_files(tmp_path) == shard_files(reference)


@pytest.mark.slow
def test_resume_after_an_interrupt_is_identical(reference, tmp_path):
    with interrupted_after(1), pytest.raises(KeyboardInterrupt):
        generate(rigid_config(), out=tmp_path, progress=False)
    man = json.loads((tmp_path / "manifest.json").read_text())
    assert not man["complete"] and list((tmp_path / ".partial").rglob("chunk_*.npz"))
    s = generate(rigid_config(), out=tmp_path, progress=False)
    # 4 one-run chunks: the first was recorded; the second, finished as the kill came, was not
    assert s.manifest["complete"] and s.runs_this_call == 3
    assert shard_files(tmp_path) == shard_files(reference)


@pytest.mark.slow
def test_pose_shards_do_not_depend_on_load(reference, tmp_path, monkeypatch):
    """Every swept-body edge check 1 ms slower (a loaded machine): the same bytes, since the
    expert's budget is an iteration count (its timeout is a safety net that never fires)."""
    import time

    from lit_symplan.planners import ompl_se3
    real = ompl_se3.pose_segment_free

    def slow(*a):
        time.sleep(0.001)
        return real(*a)
    calls = []
    monkeypatch.setattr(ompl_se3, "pose_segment_free", lambda *a: calls.append(1) or slow(*a))
    generate(rigid_config(), out=tmp_path, progress=False)
    assert len(calls) > 20 and shard_files(tmp_path) == shard_files(reference)


@pytest.mark.parametrize("name", ["rigid_tiny", "rigid_cpu", "rigid_paper"])
def test_rigid_presets_are_pose_presets_of_the_one_format(name):
    cfg = load_config(PRESETS / f"{name}.yaml")
    assert cfg.space == "se3" and cfg.expert_data.dim == 7 and cfg.out == f"data/{name}"
    assert cfg.planner["class_path"].endswith("RigidExpert")
    assert cfg.planner["init_args"]["refine_iters"] == 20
    assert cfg.envs[0] == 0 and cfg.reversals
    # negative control: the same keys as the point mass hash differently (and r3 keeps its old hash)
    r3 = GenerateConfig.from_dict({**cfg.as_dict(), "space": "r3"})
    assert r3.config_hash() != cfg.config_hash() and "space" not in r3.data_dict()


def test_the_body_is_part_of_the_config_hash(monkeypatch):
    from lit_symplan.data import expert_data
    h = rigid_config().config_hash()
    monkeypatch.setattr(expert_data, "L_BODY_OFFSETS", L_BODY_OFFSETS * 1.5)
    assert rigid_config().config_hash() != h


def test_the_old_rigid_format_is_told_the_new_one():
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['envs', 'expert'\].*planner: \{class_path: "
                                         r"lit_symplan.planners.rigid_expert.RigidExpert"):
        GenerateConfig.from_dict({"space": "se3", "envs": "0-3", "expert": {}, "splits": {"train": "0"},
                                  "planner": EXPERT})
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['bogus'\]; known keys: \[[^;]*\]$"):
        rigid_config(bogus=1)                                 # no hint where it does not apply


def test_bad_space_is_one_line():
    with pytest.raises(ValueError, match=r"unknown state space 'so3'; known: \['panda', 'r3', 'se3'\]"):
        rigid_config(space="so3")


def test_scene_is_the_benchmark_scene(reference):
    d = load_shard(reference / "env_0000.npz")
    assert np.array_equal(d["sphere_centers"], make_scene(0).sphere_centers)

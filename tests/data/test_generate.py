"""Expert generation: shard layout, failure accounting, determinism across workers and chunking."""
from __future__ import annotations

import json

import numpy as np
import pytest
from gen_helpers import assert_same_arrays, shard_files, toy_config

from lit_symplan.benchmark import make_scene, training_pairs
from lit_symplan.constants import ROBOT_RADIUS
from lit_symplan.data.backends import TaskError
from lit_symplan.data.generate import generate
from lit_symplan.data.manifest import load_dataset_index
from lit_symplan.data.shards import load_shard
from lit_symplan.geometry.compiled import min_sdf_along_paths


@pytest.fixture(scope="module")
def toy_dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("toy_gen")
    summary = generate(toy_config(), out=out, progress=False)
    return out, summary


def test_layout_every_row_runs_start_to_goal_and_reversals_mirror(toy_dataset):
    out, _ = toy_dataset
    cfg = toy_config()
    for e in cfg.envs:
        d = load_shard(out / f"env_{e:04d}.npz")
        R, M = d["paths"].shape[:2]
        assert M == cfg.runs_per_pair and R == 2 * (cfg.pairs_per_env - len(d["dropped_pairs"]))
        assert np.allclose(d["paths"][:, :, 0], d["start"][:, None]) and np.allclose(d["paths"][:, :, -1],
                                                                                     d["goal"][:, None])
        fwd, rev = slice(0, None, 2), slice(1, None, 2)
        assert not d["reversed"][fwd].any() and d["reversed"][rev].all()
        assert np.array_equal(d["paths"][rev], d["paths"][fwd][:, :, ::-1])
        assert np.array_equal(d["start"][rev], d["goal"][fwd]) and np.array_equal(d["pair_index"][rev],
                                                                                  d["pair_index"][fwd])
        s, g = training_pairs(e, cfg.pairs_per_env)
        k = d["pair_index"][fwd]
        assert np.array_equal(d["start"][fwd], s[k]) and np.array_equal(d["goal"][fwd], g[k])
        assert set(k) | set(d["dropped_pairs"]) == set(range(cfg.pairs_per_env))
        # padding: entries past n_valid repeat the valid ones cyclically
        for r in range(R):
            v = int(d["n_valid"][r])
            assert 1 <= v <= M
            for j in range(v, M):
                assert np.array_equal(d["paths"][r, j], d["paths"][r, j % v])
        # everything stored is free under the dense check
        if R:
            assert (min_sdf_along_paths(d["paths"].reshape(-1, 64, 3), make_scene(e)) >= ROBOT_RADIUS).all()


def test_failures_are_counted_not_dropped_silently(toy_dataset):
    out, _ = toy_dataset
    man = json.loads((out / "manifest.json").read_text())
    assert man["complete"] and man["counts"]["envs_done"] == 6
    for e, entry in man["envs"].items():
        d = load_shard(out / entry["shard"])
        st = json.loads(str(d["stats"]))
        assert entry["runs"] == 8 * 2 and entry["runs_failed"] == entry["runs"] - entry["runs_ok"]
        assert sum(entry["failures"].values()) == entry["runs_failed"] == st["runs"] - st["runs_ok"]
        assert entry["pairs_dropped"] == len(d["dropped_pairs"])
        assert entry["paths_valid"] == int(d["n_valid"][::2].sum() * 2)
    c = man["counts"]
    assert c["runs_failed"] > 0 and c["pairs_dropped"] > 0          # the toy planner does fail
    reasons = set().union(*(x["failures"] for x in man["envs"].values()))
    assert {"timeout", "dense_check"} <= reasons
    assert man["layout"]["paths_per_pair"] == 4 and man["generator_version"]


def test_claimed_success_is_rechecked_densely(tmp_path):
    """Negative control: a planner that always claims success; colliding paths must not be stored."""
    s = generate(toy_config("StraightLine", min_valid_runs=1), out=tmp_path, progress=False)
    man = s.manifest
    assert man["counts"]["runs_failed"] > 0
    assert set().union(*(x["failures"] for x in man["envs"].values())) == {"dense_check"}
    for e in toy_config().envs:
        d = load_shard(tmp_path / f"env_{e:04d}.npz")
        if len(d["start"]):
            assert (min_sdf_along_paths(d["paths"].reshape(-1, 64, 3), make_scene(e)) >= ROBOT_RADIUS).all()


def test_exceptions_and_bad_endpoints_are_counted(tmp_path):
    s = generate(toy_config("Sometimes", runs_per_pair=3), out=tmp_path, progress=False)
    reasons = set().union(*(x["failures"] for x in s.manifest["envs"].values()))
    assert {"exception RuntimeError", "endpoints"} <= reasons


def test_broken_planner_stops_with_a_clear_error(tmp_path):
    with pytest.raises(TaskError, match=r"env 0 chunk 0 .*toy planner is broken"):
        generate(toy_config("Raising"), out=tmp_path, progress=False)
    assert not list(tmp_path.glob("env_*.npz"))


def test_plan_many_is_used_and_agrees_with_plan(tmp_path, toy_dataset):
    # ManyDetour.plan_many loops plan() with the pair's generator, so the paths must match
    # RandomDetour's exactly (the shards differ only in their config hash).
    generate(toy_config("ManyDetour"), out=tmp_path, progress=False)
    a, b = load_shard(tmp_path / "env_0001.npz"), load_shard(toy_dataset[0] / "env_0001.npz")
    assert np.array_equal(a["paths"], b["paths"]) and np.array_equal(a["n_valid"], b["n_valid"])


def test_chunking_does_not_change_a_byte(tmp_path, toy_dataset):
    generate(toy_config(chunk_pairs=8), out=tmp_path, progress=False)
    assert shard_files(tmp_path) == shard_files(toy_dataset[0])


def test_seed_changes_the_data(tmp_path, toy_dataset):
    """Negative control for determinism: another seed gives other paths."""
    generate(toy_config(seed=1), out=tmp_path, progress=False)
    a, b = load_shard(tmp_path / "env_0001.npz"), load_shard(toy_dataset[0] / "env_0001.npz")
    assert a["paths"].shape != b["paths"].shape or not np.array_equal(a["paths"], b["paths"])


@pytest.mark.slow
def test_workers_1_and_2_give_identical_shards(tmp_path, toy_dataset):
    generate(toy_config(), out=tmp_path, workers=2, progress=False)
    assert shard_files(tmp_path) == shard_files(toy_dataset[0])      # byte-identical files
    assert_same_arrays(tmp_path, toy_dataset[0])


def test_dataset_index_lists_splits_and_shards(toy_dataset):
    idx = load_dataset_index(toy_dataset[0])
    assert idx.complete and idx.splits == {"train": [0, 1, 2, 3], "val": [248, 249]}
    assert idx.envs("val") == [248, 249] and idx.missing() == []
    assert idx.layout["rows_per_pair"] == 2 and idx.shards[3].name == "env_0003.npz"
    with pytest.raises(ValueError, match="no split 'test'"):
        idx.envs("test")


def test_dataset_index_missing(tmp_path):
    with pytest.raises(FileNotFoundError, match="manifest.json"):
        load_dataset_index(tmp_path)


def test_a_failure_reason_is_tallied_whole():
    """The tally keeps a reason's kind (up to its first colon) whole: a long one is not cut off."""
    from lit_symplan.data.expert_runs import _reason
    from lit_symplan.planners.base import PlanResult
    long = "RRT-Connect found no path within its iteration budget of 30000 iterations"
    assert _reason(PlanResult(path=None, success=False, reason=f"{long}: 30000 iterations, 1.2 s")) == long
    assert _reason(PlanResult(path=None, success=False, reason=None)) == "failed"

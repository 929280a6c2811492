"""The few-directions preset: every start-goal pair of an environment lies along its own axis.

Negative control: the benchmark's pairs (``directions: null``) point every way. The preset changes
nothing else: without the key a config keeps its hash, and the pairs stay free and far enough apart.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from gen_helpers import toy_config

from lit_symplan.benchmark import MIN_SEPARATION, SAMPLE_BOUND, make_scene, training_pairs
from lit_symplan.benchmark.directions import env_directions, few_direction_pairs
from lit_symplan.constants import ROBOT_RADIUS
from lit_symplan.data.config import GenerateConfig, load_config
from lit_symplan.data.generate import generate
from lit_symplan.data.shards import load_shard
from lit_symplan.geometry.compiled import scene_arrays, sdf_point

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


def directions_of(start: np.ndarray, goal: np.ndarray) -> np.ndarray:
    u = goal - start
    return u / np.linalg.norm(u, axis=1, keepdims=True)


def axis_spread(u: np.ndarray, axes: np.ndarray) -> float:
    """The largest angle-sine between a pair's direction and the nearest of the axes (0: all on an axis)."""
    sines = np.linalg.norm(np.cross(u[:, None], axes[None]), axis=-1)      # (P, k), exact near 0
    return float(sines.min(1).max())


@pytest.mark.parametrize("k", [1, 3])
@pytest.mark.parametrize("env", [0, 7])
def test_pairs_share_their_environments_axes_and_stay_valid(env, k):
    scene = make_scene(env)
    s, g = few_direction_pairs(env, 40, 0, scene, k, stream=37)
    axes = env_directions(env, k, 0)
    u = directions_of(s, g)
    assert axis_spread(u, axes) < 1e-9
    assert np.all(np.linalg.norm(g - s, axis=1) >= MIN_SEPARATION)
    assert np.all(np.abs(s) <= SAMPLE_BOUND) and np.all(np.abs(g) <= SAMPLE_BOUND)
    arrs = scene_arrays(scene)
    ns, nb = arrs[1].shape[0], arrs[3].shape[0]
    assert min(sdf_point(*p, *arrs, ns, nb) for p in np.concatenate([s, g])) >= ROBOT_RADIUS
    assert set(np.sign(np.round(u @ axes[0], 6))) == {-1.0, 1.0} or k > 1     # both ways along it
    assert np.linalg.norm(g - s, axis=1).std() > 0.05                          # and many lengths


def test_the_benchmarks_pairs_point_every_way():
    """Negative control: the same measure on the ordinary training pairs is far from one axis."""
    s, g = training_pairs(0, 40)
    assert axis_spread(directions_of(s, g), env_directions(0, 1, 0)) > 0.9


def test_environments_get_different_axes():
    a, b = env_directions(0, 1, 0)[0], env_directions(1, 1, 0)[0]
    assert abs(a @ b) < 0.999
    with pytest.raises(ValueError, match="positive integer"):
        env_directions(0, 0, 0)


def test_preset_is_the_cpu_data_but_for_directions():
    cpu = load_config(CONFIGS / "data" / "cpu.yaml")
    one = load_config(CONFIGS / "data" / "cpu_one_direction.yaml")
    assert one.directions == 1 and cpu.directions is None
    assert one.data_dict() == cpu.data_dict() | {"directions": 1}
    assert "directions" not in cpu.data_dict()             # old datasets keep their config hash
    assert one.config_hash() != cpu.config_hash()


@pytest.mark.parametrize("change,match", [({"directions": 0}, "directions"), ({"directions": 1.5}, "integer"),
                                          ({"directions": 1, "space": "se3"}, "point mass")])
def test_bad_directions_are_one_line(change, match):
    raw = {"splits": {"train": "0-1"}, "planner": "expert"} | change
    with pytest.raises(ValueError, match=match):
        GenerateConfig.from_dict(raw)


def test_generated_shards_hold_pairs_along_one_axis(tmp_path):
    cfg = toy_config(directions=1, splits={"train": "0-1"}, pairs_per_env=24, runs_per_pair=4)
    generate(cfg, out=tmp_path, progress=False)
    for e in cfg.envs:
        d = load_shard(tmp_path / f"env_{e:04d}.npz")
        assert len(d["start"]) >= 2          # some pairs were planned and stored (both ways)
        assert axis_spread(directions_of(d["start"], d["goal"]), env_directions(e, 1, 0)) < 1e-9

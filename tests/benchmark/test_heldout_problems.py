"""Held-out and training start-goal problems: the paper's 500, fixed across processes."""
import subprocess
import sys

import numpy as np
import pytest
import torch

from lit_symplan.benchmark import (
    MIN_SEPARATION,
    SAMPLE_BOUND,
    Problem,
    env_problems,
    heldout_problems,
    make_scene,
    parse_env_range,
    problems_hash,
    sample_pairs,
    training_pairs,
)
from lit_symplan.benchmark.problems import _HELDOUT_STREAM, _TRAIN_STREAM
from lit_symplan.constants import ROBOT_RADIUS
from lit_symplan.geometry import Scene, collision_free, compiled, sdf

# sha256 of the 500 held-out problems (env, start, goal in float64 rounded to 1e-12), generator
# "pointmass3d-v1", written out here too: a change means every reported number was measured on
# other problems, so the package constant may not drift silently.
HELDOUT_HASH = "b4ca3e0b6a5982269f853687976c694bffda3c8c8dbcb7a326a0de5e1e42b44e"


def test_the_package_constant_is_the_pinned_hash():
    from lit_symplan.benchmark import HELDOUT_SHA256
    assert HELDOUT_SHA256 == HELDOUT_HASH


@pytest.fixture(scope="module")
def problems():
    return heldout_problems()


def test_the_500_heldout_problems(problems):
    assert len(problems) == 500
    envs = np.array([p.env_index for p in problems])
    assert np.array_equal(np.unique(envs), np.arange(250, 300)) and np.all(np.bincount(envs)[250:] == 10)
    assert [p.pair_index for p in problems[:10]] == list(range(10))
    assert problems_hash(problems) == HELDOUT_HASH


def test_heldout_identical_in_a_fresh_process(problems):
    script = ("from lit_symplan.benchmark import heldout_problems, problems_hash;"
              "print(problems_hash(heldout_problems()))")
    env = {"PYTHONHASHSEED": "7", "NUMBA_NUM_THREADS": "2", "OMP_NUM_THREADS": "2", "PATH": "/usr/bin:/bin"}
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env,
                         check=True, timeout=120)
    assert out.stdout.strip() == problems_hash(problems) == HELDOUT_HASH


def test_hash_sees_every_coordinate(problems):
    """Control for the hash itself: a 1e-9 move of one goal, or reordering, changes it."""
    p = problems[123]
    moved = list(problems)
    moved[123] = Problem(p.env_index, p.start, p.goal + np.array([0, 1e-9, 0]), p.pair_index)
    assert problems_hash(moved) != HELDOUT_HASH
    assert problems_hash(problems[::-1]) != HELDOUT_HASH


def test_heldout_ends_free_separated_and_in_bounds(problems):
    """Checked with the torch sdf (the sampler used numba): ends free for the robot sphere."""
    batch_env = np.array([p.env_index for p in problems])
    s, g = np.stack([p.start for p in problems]), np.stack([p.goal for p in problems])
    for e in range(250, 300):
        scene = make_scene(e)
        sel = batch_env == e
        assert np.all(sdf(torch.from_numpy(s[sel]), scene).numpy() >= ROBOT_RADIUS)
        assert np.all(sdf(torch.from_numpy(g[sel]), scene).numpy() >= ROBOT_RADIUS)
    assert np.all(np.linalg.norm(g - s, axis=-1) >= MIN_SEPARATION)
    assert np.all(np.abs(np.concatenate([s, g])) <= SAMPLE_BOUND)


def test_straight_line_calibration(problems):
    """The straight segment is free on ~16 % of the 500 (paper: 15.6 %); numba and torch agree."""
    s, g = np.stack([p.start for p in problems]), np.stack([p.goal for p in problems])
    lam = np.linspace(0, 1, 64)[None, :, None]
    x = s[:, None] + lam * (g - s)[:, None]
    env = np.array([p.env_index for p in problems])
    from lit_symplan.benchmark import make_scenes
    batch = make_scenes(range(250, 300))
    c = compiled.clearance_multi(x, env - 250, batch)
    rate = float(np.mean(c >= 0))
    assert 0.13 <= rate <= 0.19, rate
    sel = env < 255                                                      # torch on a slice: same flags
    free_t = collision_free(x[sel].reshape(5, 10, 64, 3), make_scenes(range(250, 255))).reshape(-1)
    assert np.array_equal(free_t, c[sel] >= 0)


def test_training_and_heldout_pairs_are_disjoint():
    """Different random streams: no training pair coincides with a held-out pair of the same env.
    Control: drawing 'training' pairs from the held-out stream reproduces the test pairs."""
    for e in (0, 250, 299):
        test = env_problems(e, 10, _HELDOUT_STREAM)
        ts, tg = np.stack([p.start for p in test]), np.stack([p.goal for p in test])
        s, g = training_pairs(e, 600)
        gap = np.maximum(np.linalg.norm(s[:, None] - ts[None], axis=-1),
                         np.linalg.norm(g[:, None] - tg[None], axis=-1))
        assert gap.min() > 1e-6
        leak = env_problems(e, 600, _HELDOUT_STREAM)
        ls = np.stack([p.start for p in leak])
        assert np.linalg.norm(ls[:, None] - ts[None], axis=-1).min() == 0.0      # control detects a leak
    assert _TRAIN_STREAM != _HELDOUT_STREAM


def test_training_pairs_deterministic_free_separated():
    s, g = training_pairs(3, 50)
    s2, g2 = training_pairs(3, 50)
    assert np.array_equal(s, s2) and np.array_equal(g, g2) and s.shape == (50, 3)
    scene = make_scene(3)
    assert np.all(sdf(s, scene) >= ROBOT_RADIUS) and np.all(sdf(g, scene) >= ROBOT_RADIUS)
    assert np.all(np.linalg.norm(g - s, axis=-1) >= MIN_SEPARATION)
    # a prefix is stable: asking for more pairs does not change the first ones
    s3, _ = training_pairs(3, 80)
    assert np.array_equal(s3[:50], s)


def test_sample_pairs_errors():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="n_pairs must be >= 0"):
        sample_pairs(make_scene(0), -1, rng)
    full = Scene(np.zeros((0, 3)), np.zeros(0), np.zeros((1, 3)), np.full((1, 3), 2.0), np.eye(3)[None])
    with pytest.raises(ValueError, match="could not sample 2 free start-goal pairs"):
        sample_pairs(full, 2, rng)
    s, g = sample_pairs(make_scene(0), 0, rng)
    assert s.shape == (0, 3) and g.shape == (0, 3)


def test_parse_env_range():
    assert parse_env_range("250-299") == list(range(250, 300))
    assert parse_env_range("250,252,260-262") == [250, 252, 260, 261, 262]
    assert parse_env_range(" 7 ") == [7]
    for bad in ("299-250", "a-b", "", "-3", "1-2-3"):
        with pytest.raises(ValueError, match="bad environment range"):
            parse_env_range(bad)


def test_a_problem_named_env_pair_is_that_held_out_problem_and_a_bad_name_is_one_line():
    from lit_symplan.benchmark.streams import heldout_problem_named, heldout_problems_for, scene_for
    from lit_symplan.geometry.spaces import space_named
    r3 = space_named("r3")
    p, scene = heldout_problem_named(r3, "251/1")
    want = heldout_problems_for(r3, [251], 2)[1]
    assert (p.env_index, p.pair_index) == (251, 1) and np.array_equal(p.start, want.start)
    ref = scene_for(r3, 251)
    assert np.array_equal(p.goal, want.goal)
    assert all(np.array_equal(np.asarray(getattr(scene, k)), np.asarray(getattr(ref, k)))
               for k in ("sphere_centers", "sphere_radii", "box_centers", "box_rotations"))
    for bad, message in (("251", "not env/pair"), ("a/1", "not env/pair"), ("251/1/2", "not env/pair"),
                         ("251/-1", "no held-out problem")):
        with pytest.raises(ValueError, match=message):
            heldout_problem_named(r3, bad)

"""OMPL SE(3) expert, the swept-body edge check and the rigid evaluation (pose shards: tests/data)."""
import numpy as np
import pytest
import torch
from rigid_helpers import pose_geodesic

from lit_symplan.benchmark import make_scene
from lit_symplan.benchmark.rigid_problems import rigid_heldout_problems
from lit_symplan.eval.floors import GeodesicSampler
from lit_symplan.eval.metrics import summarize
from lit_symplan.eval.protocol import evaluate_classical, evaluate_sampler
from lit_symplan.eval.results import recheck
from lit_symplan.geometry.body import L_BODY_MAX_OFFSET, L_BODY_OFFSETS
from lit_symplan.geometry.compiled import scene_arrays
from lit_symplan.geometry.pose_collision import pose_clearance, pose_segment_free
from lit_symplan.geometry.poses import pose_distance
from lit_symplan.geometry.so3 import quat_angle
from lit_symplan.geometry.spaces import SE3Poses
from lit_symplan.planners.common import PLAN_MARGIN, ends_margin
from lit_symplan.planners.rigid_expert import RigidExpert, elastic_round


@pytest.fixture(scope="module")
def problems():
    return rigid_heldout_problems(envs=[250, 251], pairs=3)


@pytest.fixture(scope="module")
def expert():
    return RigidExpert()


def test_heldout_problems_are_free_and_separated(problems):
    from lit_symplan.geometry.pose_collision import body_clearance
    assert len(problems) == 6
    for p in problems:
        sc = make_scene(p.env_index)
        assert body_clearance(np.stack([p.start, p.goal]), sc).min() >= 0
        assert np.linalg.norm(p.goal[:3] - p.start[:3]) >= 1.0
        assert abs(np.linalg.norm(p.start[3:]) - 1) < 1e-12
    again = rigid_heldout_problems(envs=[250, 251], pairs=3)
    assert all(np.array_equal(a.start, b.start) and np.array_equal(a.goal, b.goal) for a, b in zip(problems,
                                                                                                   again))


def test_ompl_distance_is_our_se3_metric(expert, problems):
    ctx = expert.context(make_scene(250))
    for p in problems[:3]:
        assert ctx.distance(p.start, p.goal) == pytest.approx(float(pose_distance(p.start, p.goal)), rel=1e-9)


def test_segment_check_agrees_with_dense_check():
    """Continuous check free => dense samples free; dense samples collide => continuous check fails."""
    scene = make_scene(257)
    full = scene_arrays(scene) + (20, 20)
    rng = np.random.default_rng(0)
    n_free = n_col = 0
    for _ in range(60):
        p = np.concatenate([rng.uniform(-0.9, 0.9, (2, 3)), rng.normal(size=(2, 4))], 1)
        p[:, 3:] /= np.linalg.norm(p[:, 3:], axis=1, keepdims=True)
        p[1, :3] = p[0, :3] + 0.15 * (p[1, :3] - p[0, :3])          # short segments: some free
        free = pose_segment_free(p[0], p[1], L_BODY_OFFSETS, L_BODY_MAX_OFFSET, 0.03, *full, 1e-4)
        dense = pose_clearance(p, scene, spacing=0.002)
        if free:
            assert dense >= 0
            n_free += 1
        if dense < 0:
            assert not free
            n_col += 1
    assert n_free > 3 and n_col > 3                                 # both branches exercised


def test_expert_solves_and_is_deterministic(expert, problems):
    for p in problems[:3]:
        sc = make_scene(p.env_index)
        r = expert.plan(sc, p.start, p.goal, np.random.default_rng(5))
        assert r.success, r.reason
        assert r.path.shape == (64, 7)
        np.testing.assert_array_equal(r.path[0], p.start)
        np.testing.assert_array_equal(r.path[-1], p.goal)
        np.testing.assert_allclose(np.linalg.norm(r.path[:, 3:], axis=1), 1, atol=1e-9)
        assert pose_clearance(r.path, sc) >= 0
        r2 = expert.plan(sc, p.start, p.goal, np.random.default_rng(5))
        np.testing.assert_array_equal(r.path, r2.path)


def test_expert_rejects_colliding_start_and_bad_rng(expert):
    sc = make_scene(250)
    inside = np.r_[sc.sphere_centers[0], 1.0, 0, 0, 0]
    goal = np.r_[0.0, 0, 0, 1, 0, 0, 0]
    r = expert.plan(sc, inside, goal, np.random.default_rng(0))
    assert not r.success and "start in collision" in r.reason
    with pytest.raises(ValueError, match="Generator"):
        expert.plan(sc, inside, goal, rng=0)
    with pytest.raises(ValueError, match="timeout"):
        RigidExpert(timeout=0)
    with pytest.raises(ValueError, match="max_iterations must be an integer"):
        RigidExpert(max_iterations=0.5)
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError, match="shortcut_rounds must be an integer"):
            RigidExpert(shortcut_rounds=bad)


def _turn_and_length(path):
    """Total rotation turned (rad) and translation length of a pose path (64, 7)."""
    q = torch.as_tensor(path[:, 3:])
    travel = np.linalg.norm(np.diff(path[:, :3], axis=0), axis=1).sum()
    return float(quat_angle(q[1:], q[:-1]).sum()), float(travel)


def test_more_shortcut_rounds_straighten_the_expert(problems):
    """Ten rounds of partial shortcutting: every path still free, and over the problems less turning
    and no longer translation than one round from the same seeds (the data's rotation wander).
    The control: zero rounds (the raw RRT-Connect polyline) turns and travels the most."""
    totals = {}
    for rounds in (0, 1, 10):
        ex, turn, length = RigidExpert(shortcut_rounds=rounds), 0.0, 0.0
        for p in problems:
            sc = make_scene(p.env_index)
            r = ex.plan(sc, p.start, p.goal, np.random.default_rng(7))
            assert r.success, (rounds, r.reason)
            assert pose_clearance(r.path, sc) >= 0
            t, n = _turn_and_length(r.path)
            turn, length = turn + t, length + n
        totals[rounds] = (turn, length)
    assert totals[10][0] < totals[1][0] < totals[0][0], totals
    assert totals[10][1] <= totals[1][1] < totals[0][1], totals


def test_elastic_round_keeps_endpoints_and_unit_norm():
    rng = np.random.default_rng(1)
    x = pose_geodesic(np.r_[rng.uniform(-1, 1, 3), 1, 0, 0, 0],
                            np.r_[rng.uniform(-1, 1, 3), 0, 1, 0, 0])
    x[10:20, :3] += 0.1
    y = elastic_round(x, 0.5)
    np.testing.assert_array_equal(y[[0, -1]], x[[0, -1]])
    np.testing.assert_allclose(np.linalg.norm(y[:, 3:], axis=1), 1, atol=1e-12)
    # smoothing shortens the detour
    assert pose_distance(y[:-1], y[1:]).sum() < pose_distance(x[:-1], x[1:]).sum()


def test_evaluate_floor_and_expert(problems, expert):
    """The one protocol on poses: the geodesic floor and the SE(3) expert, rechecked from the arrays."""
    scenes = {e: make_scene(e) for e in (250, 251)}
    d = evaluate_sampler(GeodesicSampler(SE3Poses()), problems, scenes, samples=2, steps=0, progress=False,
                         kind="floor", warmup=False)
    assert d["samples"].shape == (6, 2, 64, 7) and d["free"].shape == (6, 2)
    assert str(d["state_space"]) == "se3" and d["start"].shape == (6, 7)
    assert recheck(d)["ok"]
    e = evaluate_classical(expert, problems, scenes, progress=False, space=SE3Poses())
    assert [int(q) for q in e["query_env"]] == [0, 0, 0, 1, 1, 1]
    np.testing.assert_array_equal(e["start"], np.stack([p.start for p in problems]))
    assert summarize(e)["free"] == 100.0 and recheck(e)["ok"]
    # negative control: a sample pushed through an obstacle is recomputed as not free
    bad = dict(e)
    X = e["samples"].copy()
    X[0, 0, 32, :3] = scenes[problems[0].env_index].sphere_centers[0]
    bad["samples"] = X
    rep = recheck(bad)
    assert not rep["ok"] and rep["free_mismatch"] == 1


def test_ends_margin_halves_to_what_the_ends_allow():
    assert ends_margin(PLAN_MARGIN, 0.5) == PLAN_MARGIN
    assert ends_margin(PLAN_MARGIN, 0.9 * PLAN_MARGIN) == 0.0      # the default: as before, no margin
    assert ends_margin(0.02, 0.5) == 0.02
    assert ends_margin(0.02, 0.007) == 0.005
    assert ends_margin(0.02, 0.0015) == 0.00125
    assert ends_margin(0.02, 0.0005) == 0.0
    assert ends_margin(0.0, 0.0) == 0.0


def test_a_larger_margin_buys_the_data_clearance(problems):
    """margin 0.02: every delivered path keeps the body 0.02 (or what its ends allow) from the scene
    by the dense check; the control (the default margin) grazes closer on these problems."""
    from lit_symplan.geometry.pose_collision import body_clearance
    wide, tight = RigidExpert(margin=0.02), RigidExpert()
    closer = 0
    for p in problems:
        sc = make_scene(p.env_index)
        allowed = ends_margin(0.02, min(body_clearance(p.start, sc), body_clearance(p.goal, sc)))
        r = wide.plan(sc, p.start, p.goal, np.random.default_rng(3))
        assert r.success, r.reason
        assert r.info["margin"] == allowed
        assert pose_clearance(r.path, sc) >= allowed - 1e-12
        t = tight.plan(sc, p.start, p.goal, np.random.default_rng(3))
        closer += pose_clearance(t.path, sc) < allowed
    assert closer >= 1

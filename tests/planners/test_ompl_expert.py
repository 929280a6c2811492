"""OMPL adapter and expert: determinism given the rng, diversity across draws, plan_many."""
import numpy as np
import pytest
from helpers import blocked_problems, reference_clearance

from lit_symplan.planners import Expert, RRTConnect


@pytest.fixture(scope="module")
def hard():
    return blocked_problems(2)


def test_rrt_deterministic_given_rng(hard):
    scene, p = hard[0]
    rrt = RRTConnect()
    a = rrt.plan(scene, p.start, p.goal, np.random.default_rng(11))
    b = RRTConnect().plan(scene, p.start, p.goal, np.random.default_rng(11))
    c = rrt.plan(scene, p.start, p.goal, np.random.default_rng(12))
    assert a.success and b.success and c.success
    assert np.array_equal(a.path, b.path)
    assert not np.array_equal(a.path, c.path)          # negative control: the seed matters


def test_budget_arguments_are_checked():
    with pytest.raises(ValueError, match="max_iterations must be an integer >= 1, got 2.5"):
        RRTConnect(max_iterations=2.5)
    with pytest.raises(ValueError, match="timeout must be positive"):
        RRTConnect(timeout=0)


def test_rrt_motion_validator_edges_pass_dense_check(hard):
    rrt = RRTConnect()
    for scene, p in hard:
        for seed in range(5):
            X, _ = rrt.solve_polyline(scene, p.start, p.goal, np.random.default_rng(seed))
            assert X is not None and reference_clearance(X, scene) >= 0


def test_rrt_budget_is_an_iteration_count(hard):
    """A blocked query fails within 1 iteration and is solved within the default count (control)."""
    scene, p = hard[0]
    r = RRTConnect(max_iterations=1).plan(scene, p.start, p.goal, np.random.default_rng(0))
    assert not r.success and r.reason.startswith("no exact solution") and "safety net" not in r.reason
    assert RRTConnect().plan(scene, p.start, p.goal, np.random.default_rng(0)).success


def test_rrt_safety_net_expiry_is_the_failure_reason(hard):
    scene, p = hard[0]
    r = RRTConnect(timeout=1e-9).plan(scene, p.start, p.goal, np.random.default_rng(0))
    assert not r.success and "wall-clock safety net of 1e-09 s expired" in r.reason


def test_rrt_result_does_not_depend_on_load(hard, monkeypatch):
    """Every edge check made >= 20 ms slower (a loaded machine): the same paths, seed for seed.
    Control: a wall-clock budget (the safety net set to 0.1 s) under the same load fails: seed 2
    needs 41 edge checks, and 5 of them (>= 0.1 s of sleep) come long before its solution; the
    sleeps bound the time from below, so no assertion needs a fast or an idle machine."""
    import time

    from lit_symplan.planners import ompl_rrt
    scene, p = hard[1]
    idle = [RRTConnect().plan(scene, p.start, p.goal, np.random.default_rng(s)) for s in (1, 2)]
    real = ompl_rrt.segment_free

    def slow(*a):
        time.sleep(0.02)
        return real(*a)
    monkeypatch.setattr(ompl_rrt, "segment_free", slow)
    loaded = [RRTConnect().plan(scene, p.start, p.goal, np.random.default_rng(s)) for s in (1, 2)]
    for a, b in zip(idle, loaded):
        assert a.success and b.success and np.array_equal(a.path, b.path)
    timed = RRTConnect(timeout=0.1).plan(scene, p.start, p.goal, np.random.default_rng(2))
    assert not timed.success and "safety net of 0.1 s expired" in timed.reason


def test_expert_plan_many_deterministic_and_diverse(hard):
    scene, p = hard[0]
    ex = Expert()
    a = ex.plan_many(scene, p.start, p.goal, 3, np.random.default_rng(7))
    b = Expert().plan_many(scene, p.start, p.goal, 3, np.random.default_rng(7))
    assert all(r.success for r in a)
    for ra, rb in zip(a, b):
        assert np.array_equal(ra.path, rb.path)
        assert reference_clearance(ra.path, scene) >= 0
        assert np.array_equal(ra.path[0], p.start) and np.array_equal(ra.path[-1], p.goal)
    assert not np.array_equal(a[0].path, a[1].path)


def test_expert_plan_equals_first_of_plan_many(hard):
    scene, p = hard[1]
    one = Expert().plan(scene, p.start, p.goal, np.random.default_rng(2))
    many = Expert().plan_many(scene, p.start, p.goal, 2, np.random.default_rng(2))
    assert np.array_equal(one.path, many[0].path)


def test_expert_bad_args(hard):
    scene, p = hard[0]
    with pytest.raises(ValueError, match="n must"):
        Expert().plan_many(scene, p.start, p.goal, 0, np.random.default_rng(0))
    with pytest.raises(ValueError, match="rng"):
        Expert().plan(scene, p.start, p.goal, 3)
    with pytest.raises(ValueError, match="attempts"):
        Expert(attempts=0)


def test_end_closer_than_the_planning_margin_still_plans(hard):
    """Held-out ends only guarantee sdf >= rho; the planners must not reject (or wait on) an end
    whose clearance is below their 1e-3 planning margin."""
    from lit_symplan.planners.common import SceneArrays
    scene, p = hard[0]
    arr = SceneArrays(scene)
    c, r = np.asarray(scene.sphere_centers, float), np.asarray(scene.sphere_radii, float)
    for i in range(len(r)):
        for u in np.eye(3):
            q = c[i] + u * (r[i] + 0.03 + 2e-4)
            if np.all(np.abs(q) < 0.95) and abs(arr.sdf(q) - 0.03 - 2e-4) < 1e-9:
                break
        else:
            continue
        break
    assert 0 <= arr.sdf(q) - 0.03 < 1e-3
    for planner in (RRTConnect(), Expert()):
        res = planner.plan(scene, q, p.goal, np.random.default_rng(0))
        assert res.success, res.reason
        assert reference_clearance(res.path, scene) >= 0

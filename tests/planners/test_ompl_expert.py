"""OMPL adapter and expert: determinism given the rng, diversity across draws, plan_many."""
import numpy as np
import pytest

from lit_symplan.planners import Expert, RRTConnect

from helpers import blocked_problems, reference_clearance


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


def test_rrt_motion_validator_edges_pass_dense_check(hard):
    rrt = RRTConnect()
    for scene, p in hard:
        for seed in range(5):
            X, _ = rrt.solve_polyline(scene, p.start, p.goal, np.random.default_rng(seed))
            assert X is not None and reference_clearance(X, scene) >= 0


def test_rrt_timeout_reports_failure(hard):
    scene, p = hard[0]
    r = RRTConnect(timeout=1e-9).plan(scene, p.start, p.goal, np.random.default_rng(0))
    # a zero budget may still connect on the first extension; if not, the failure is reported
    assert r.success or "no exact solution" in r.reason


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
        assert res.success and res.seconds < 0.5, res.reason
        assert reference_clearance(res.path, scene) >= 0

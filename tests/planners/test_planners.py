"""Every planner: (64, 3) float64 path with exact endpoints that passes the dense check, or a
failure with a reason; bad input is a ValueError; start/goal in collision is reported."""
import numpy as np
import pytest
from helpers import blocked_problems, point_in_collision, problems, reference_clearance

from lit_symplan.constants import N_WAYPOINTS
from lit_symplan.planners import PLANNERS, ClassicalPlanner, PlanResult, StraightLine


@pytest.fixture(scope="module")
def cases():
    free = [(s, p) for s, p in problems((250, 251), 5)
            if reference_clearance(np.linspace(p.start, p.goal, 64), s) >= 0][:1]
    return free + blocked_problems(3)


@pytest.mark.parametrize("name", sorted(PLANNERS))
def test_planner_contract(name, cases):
    planner = PLANNERS[name]()
    assert isinstance(planner, ClassicalPlanner) and planner.name == name
    n_ok = 0
    for k, (scene, p) in enumerate(cases):
        r = planner.plan(scene, p.start, p.goal, np.random.default_rng(k))
        assert isinstance(r, PlanResult) and r.seconds > 0
        if r.path is not None:
            assert r.path.shape == (N_WAYPOINTS, 3) and r.path.dtype == np.float64
            assert np.array_equal(r.path[0], p.start) and np.array_equal(r.path[-1], p.goal)
        if r.success:
            assert reference_clearance(r.path, scene) >= 0
            n_ok += 1
        else:
            assert r.reason
    if name in ("rrt_connect", "expert", "trajopt", "chomp"):
        assert n_ok == len(cases)          # each solves every one of these (3 blocked lines)
    if name == "straight":
        assert n_ok == 1                   # negative control: only the free line is solved


@pytest.mark.parametrize("name", sorted(PLANNERS))
def test_endpoint_in_collision_is_reported(name, cases):
    scene, p = cases[0]
    bad = point_in_collision(scene)
    r = PLANNERS[name]().plan(scene, bad, p.goal, np.random.default_rng(0))
    assert not r.success and ("collision" in r.reason or "collides" in r.reason)


@pytest.mark.parametrize("name", sorted(PLANNERS))
def test_bad_query_raises(name, cases):
    scene, p = cases[0]
    with pytest.raises(ValueError, match="start"):
        PLANNERS[name]().plan(scene, np.zeros(2), p.goal, np.random.default_rng(0))
    with pytest.raises(ValueError, match="goal"):
        PLANNERS[name]().plan(scene, p.start, np.array([np.nan, 0, 0]), np.random.default_rng(0))


def test_straight_line_is_the_straight_line(cases):
    scene, p = cases[1]
    r = StraightLine().plan(scene, p.start, p.goal, np.random.default_rng(0))
    assert np.allclose(r.path, np.linspace(p.start, p.goal, 64), atol=1e-15)
    assert not r.success and r.info["clearance"] < 0

"""The Panda's expert: RRT-Connect in joint space through the shared OMPL machinery."""
import pytest

pytest.importorskip("pytorch_kinematics")
pytest.importorskip("pybullet_data")

import numpy as np  # noqa: E402

from lit_symplan.benchmark.streams import heldout_problems_for, scene_for  # noqa: E402
from lit_symplan.constants import N_WAYPOINTS  # noqa: E402
from lit_symplan.geometry.arm_collision import arm_clearance  # noqa: E402
from lit_symplan.geometry.spaces import space_named  # noqa: E402
from lit_symplan.planners.experts import expert_for  # noqa: E402
from lit_symplan.planners.ompl_rrt import CheckedSpace  # noqa: E402

ARM = space_named("panda")


@pytest.fixture(scope="module")
def problem():
    p = heldout_problems_for(ARM, [250], 2, 0)[1]
    return p, scene_for(ARM, 250)


def test_expert_plans_a_free_path_deterministically(problem):
    p, scene = problem
    expert = expert_for(ARM, max_iterations=20_000)
    a = expert.plan(scene, p.start, p.goal, np.random.default_rng(0))
    assert a.success, a.reason
    assert a.path.shape == (N_WAYPOINTS, 7)
    assert np.array_equal(a.path[0], p.start) and np.array_equal(a.path[-1], p.goal)
    assert arm_clearance(a.path, scene) >= 0
    ARM.check("path", a.path)
    b = expert.plan(scene, p.start, p.goal, np.random.default_rng(0))
    assert np.array_equal(a.path, b.path)
    assert isinstance(expert.context(scene, a.info["margin"]), CheckedSpace)


def test_expert_refuses_colliding_ends_and_bad_input(problem):
    p, scene = problem
    expert = expert_for(ARM, max_iterations=100)
    folded = np.array([0.0, 1.7, 0.0, -0.2, 0.0, 1.0, 0.0])      # onto the table
    r = expert.plan(scene, folded, p.goal, np.random.default_rng(0))
    assert not r.success and r.reason == "start in collision"
    with pytest.raises(ValueError, match="joint 4"):
        expert.plan(scene, np.array([0, 0, 0, 0.5, 0, 1, 0.0]), p.goal, np.random.default_rng(0))
    with pytest.raises(ValueError, match="max_iterations"):
        expert_for(ARM, max_iterations=0)
    with pytest.raises(ValueError, match="shortcut_rounds must be an integer"):
        expert_for(ARM, shortcut_rounds=-1)


def test_the_arm_planners_are_the_spaces(problem):
    from lit_symplan.planners import planners_for
    p, scene = problem
    planners = planners_for(ARM)
    assert sorted(planners) == ["chomp", "expert", "straight"]
    r = planners["straight"]().plan(scene, p.start, p.goal)
    assert r.path.shape == (N_WAYPOINTS, 7) and r.success == (arm_clearance(r.path, scene) >= 0)


def test_restarts_leave_a_problem_solved_at_the_first_attempt_unchanged(problem):
    p, scene = problem
    one, four = (expert_for(ARM, max_iterations=20_000, attempts=n).plan(
        scene, p.start, p.goal, np.random.default_rng(0)) for n in (1, 4))
    assert one.success and four.success and four.info["attempts"] == 1
    assert np.array_equal(one.path, four.path)
    with pytest.raises(ValueError, match="attempts must be an integer >= 1"):
        expert_for(ARM, attempts=0)


@pytest.mark.slow
@pytest.mark.parametrize("planner, range_", [("BKPIECE1", 0.3), ("BITstar", None)])
def test_the_escalation_planners_plan_free_paths_on_the_experts_checks(planner, range_):
    p, scene = heldout_problems_for(ARM, [250], 10, 0)[0], scene_for(ARM, 250)   # its straight line collides
    expert = expert_for(ARM, max_iterations=1, escalation=[(planner, 20_000, range_)])   # RRT-Connect fails
    r = expert.plan(scene, p.start, p.goal, np.random.default_rng(0))
    assert r.success, r.reason
    assert r.info["attempts"] == 2 and r.info["planner"] == planner
    assert np.array_equal(r.path[0], p.start) and np.array_equal(r.path[-1], p.goal)
    assert arm_clearance(r.path, scene) >= 0
    alone = expert_for(ARM, max_iterations=1).plan(scene, p.start, p.goal, np.random.default_rng(0))
    assert not alone.success                                    # the control: one iteration solves nothing
    with pytest.raises(ValueError, match="escalation planner must be one of"):
        expert_for(ARM, escalation=[("PRM", 10, None)])

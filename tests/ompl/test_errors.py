"""Bad input to the learned planner is one clear line: a space, dimension or bounds the model
was not trained for, a checkpoint of another space, NaN states, a scene that is not one."""
import numpy as np
import pytest
from ompl import base as ob
from ompl import geometric as og
from ompl_helpers import NEVER, BentGeodesics, heldout, iterations, ompl_problem

from lit_symplan.geometry.spaces import ArmJoints, Euclidean3, SE3Poses
from lit_symplan.ompl import LearnedPlanner, ompl_space
from lit_symplan.planners import Hybrid


def one_line(e) -> str:
    msg = str(e.value)
    assert "\n" not in msg
    return msg


def box(n: int, low: float, high: float):
    s = ob.RealVectorStateSpace(n)
    s.setBounds(low, high)
    return s


def se3(low: float, high: float):
    s = ob.SE3StateSpace()
    b = ob.RealVectorBounds(3)
    b.setLow(low)
    b.setHigh(high)
    s.setBounds(b)
    return s


@pytest.fixture(scope="module")
def scene():
    from lit_symplan.benchmark import make_scene
    return make_scene(250)


@pytest.mark.parametrize("space,ompl_state_space,words", [
    (Euclidean3(), lambda: ob.SE2StateSpace(), ["plans in r3", "SE2StateSpace"]),
    (Euclidean3(), lambda: box(2, -1, 1), ["plans in r3", "dimension 2"]),
    (Euclidean3(), lambda: box(3, -2, 2), ["bounds of coordinate 0 are [-2, 2]"]),
    (Euclidean3(), lambda: se3(-1, 1), ["plans in r3", "SE3StateSpace"]),   # a checkpoint of another space
    (SE3Poses(), lambda: box(3, -1, 1), ["plans in se3", "RealVectorStateSpace"]),
    (SE3Poses(), lambda: se3(-1, 1.5), ["bounds of coordinate 0 are [-1, 1.5]"]),
    (Euclidean3(), lambda: box(7, -1, 1), ["dimension 7"]),
], ids=["se2", "dim2", "wide", "r3-ckpt-se3-space", "se3-ckpt-r3-space", "se3-wide", "dim7"])
def test_a_space_the_model_was_not_trained_for_is_one_line(space, ompl_state_space, words, scene):
    si = ob.SpaceInformation(ompl_state_space())
    with pytest.raises(ValueError) as e:
        LearnedPlanner(si, Hybrid(BentGeodesics(space), samples=2, steps=1), scene)
    msg = one_line(e)
    assert all(w in msg for w in words), msg


def test_the_arm_needs_bounds_inside_its_joint_limits(scene):
    pytest.importorskip("pytorch_kinematics")
    ok = ompl_space(ArmJoints())
    LearnedPlanner(ob.SpaceInformation(ok), Hybrid(BentGeodesics(ArmJoints()), samples=2, steps=1), scene)
    with pytest.raises(ValueError) as e:
        LearnedPlanner(ob.SpaceInformation(box(7, -3, 3)),
                       Hybrid(BentGeodesics(ArmJoints()), samples=2, steps=1), scene)
    assert "plans in panda" in one_line(e) and "joint limits" in str(e.value)


def test_tighter_bounds_are_accepted_and_every_state_returned_keeps_them():
    space = Euclidean3()
    problems, scenes = heldout(space, pairs=10)
    p = next(p for p in problems if np.abs(np.concatenate([p.start, p.goal])).max() < 0.95)
    ss, _ = ompl_problem(space, scenes[p.env_index], p)
    ss.getStateSpace().setBounds(-0.96, 0.96)
    planner = LearnedPlanner(ss.getSpaceInformation(), Hybrid(BentGeodesics(space), samples=6, steps=1),
                             scenes[p.env_index])
    ss.setPlanner(planner)
    assert ss.solve(iterations(NEVER)[0]).asString() == "Exact solution"
    assert np.abs(planner.solution).max() <= 0.96


@pytest.mark.parametrize("checker", ["ours", "accepts-everything"])
def test_a_nan_state_is_one_line(checker, scene):
    space = Euclidean3()
    ss = og.SimpleSetup(ompl_space(space))
    if checker == "ours":
        from lit_symplan.ompl import SceneChecker
        keep = SceneChecker(space, scene)
        keep.install(ss.getSpaceInformation())
    else:
        ss.setStateValidityChecker(lambda s: True)
    si = ss.getSpaceInformation()
    a, b = si.allocState(), si.allocState()
    for i, (x, y) in enumerate(zip([np.nan, 0.0, 0.0], [0.5, 0.5, 0.5])):
        a[i], b[i] = x, y
    ss.setStartAndGoalStates(a, b)
    ss.setPlanner(LearnedPlanner(si, Hybrid(BentGeodesics(space), samples=2, steps=1), scene))
    with pytest.raises(ValueError) as e:
        ss.solve(iterations(NEVER)[0])
    assert "NaN" in one_line(e)


def test_a_start_in_collision_is_ompls_status_not_a_path():
    space = Euclidean3()
    problems, scenes = heldout(space, pairs=1)
    p = problems[0]
    scene = scenes[p.env_index]
    ss, _ = ompl_problem(space, scene, p)
    si = ss.getSpaceInformation()
    a, b = si.allocState(), si.allocState()
    centre = np.asarray(scene.sphere_centers)[0]           # inside an obstacle
    for i in range(3):
        a[i], b[i] = float(centre[i]), float(p.goal[i])
    ss.setStartAndGoalStates(a, b)
    planner = LearnedPlanner(si, Hybrid(BentGeodesics(space), samples=2, steps=1), scene)
    ss.setPlanner(planner)
    assert ss.solve(iterations(NEVER)[0]).asString() == "Invalid start" and planner.solution is None


def test_other_bad_arguments_are_one_line(scene):
    si = ob.SpaceInformation(ompl_space(Euclidean3()))
    h = Hybrid(BentGeodesics(Euclidean3()), samples=2, steps=1)
    for args, kwargs, words in [((si, h, "scene"), {}, "scene must be a lit_symplan Scene"),
                                ((si, object(), scene), {}, "expected a checkpoint path"),
                                ((si, h, scene), {"sampels": 3}, "unknown settings ['sampels']"),
                                ((si, h, scene), {"samples": 0}, "samples must be an integer >= 1")]:
        with pytest.raises(ValueError) as e:
            LearnedPlanner(*args, **kwargs)
        assert words in one_line(e), str(e.value)


@pytest.mark.slow
def test_a_missing_checkpoint_is_one_line(scene):
    """(slow: loading a checkpoint imports lightning)"""
    with pytest.raises((ValueError, FileNotFoundError)) as e:
        LearnedPlanner(ob.SpaceInformation(ompl_space(Euclidean3())), "no/such.ckpt", scene)
    assert "no/such.ckpt" in one_line(e)

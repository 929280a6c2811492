"""Bad input to the learned planner is one clear line: a space, dimension or bounds the model
was not trained for (bounds never set), a checkpoint of another space (a stand-in's and the
shipped one's), NaN states in every space, a sampler that returns NaN, a scene or a
SpaceInformation that is not one; a pose whose quaternion is not a rotation is OMPL's own
"Invalid start"."""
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


def _arm():
    try:
        import pytorch_kinematics  # noqa: F401
        return []
    except ImportError:
        return [pytest.mark.skip(reason="needs the arm extra")]


def permissive_problem(space, start, goal, checker: str, scene):
    """A SimpleSetup on our OMPL space with start, goal written raw (a pose as x, y, z, qw, qx, qy,
    qz, not normalised) and either our checks or a checker that accepts every state."""
    ss = og.SimpleSetup(ompl_space(space))
    if checker == "ours":
        from lit_symplan.ompl import SceneChecker
        ss._keep = SceneChecker(space, scene)
        ss._keep.install(ss.getSpaceInformation())
    else:
        ss.setStateValidityChecker(lambda s: True)
    si = ss.getSpaceInformation()
    a, b = si.allocState(), si.allocState()
    for st, x in ((a, start), (b, goal)):
        if space.name == "se3":
            st.setX(x[0])
            st.setY(x[1])
            st.setZ(x[2])
            r = st.rotation()
            r.w, r.x, r.y, r.z = x[3:]
        else:
            for i, v in enumerate(x):
                st[i] = v
    ss.setStartAndGoalStates(a, b)
    return ss


FREE = {"r3": [0.5, 0.5, 0.5], "se3": [0.5, 0.5, 0.5, 1.0, 0.0, 0.0, 0.0],
        "panda": [0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.7]}
NAN_CASES = [(Euclidean3(), "start", "ours"), (Euclidean3(), "goal", "accepts-everything"),
             (Euclidean3(), "start", "accepts-everything"), (SE3Poses(), "start", "accepts-everything"),
             (SE3Poses(), "goal", "accepts-everything"),
             pytest.param(ArmJoints(), "goal", "accepts-everything", marks=_arm())]


@pytest.mark.parametrize("space,which,checker", NAN_CASES)
def test_a_nan_state_is_one_line(space, which, checker, scene):
    bad = list(FREE[space.name])
    bad[1] = np.nan
    start, goal = (bad, FREE[space.name]) if which == "start" else (FREE[space.name], bad)
    ss = permissive_problem(space, start, goal, checker, scene)
    ss.setPlanner(LearnedPlanner(ss.getSpaceInformation(), Hybrid(BentGeodesics(space), samples=2, steps=1),
                                 scene))
    with pytest.raises(ValueError) as e:
        ss.solve(iterations(NEVER)[0])
    assert "NaN" in one_line(e)
    assert checker == "ours" or which in str(e.value)     # our validity checker sees it first: "a state"


@pytest.mark.parametrize("quaternion", [[0.0, 0.0, 0.0, 0.0], [2.0, 0.0, 0.0, 0.0]])
def test_a_pose_whose_quaternion_is_not_a_rotation_is_ompls_invalid_start(quaternion, scene):
    """OMPL's own bounds check refuses it (SO3StateSpace.satisfiesBounds: a unit norm); nothing is
    planned, even with a checker that accepts everything."""
    space = SE3Poses()
    ss = permissive_problem(space, [0.1, 0.2, 0.3, *quaternion], FREE["se3"], "accepts-everything", scene)
    sampler = BentGeodesics(space)
    planner = LearnedPlanner(ss.getSpaceInformation(), Hybrid(sampler, samples=2, steps=1), scene)
    ss.setPlanner(planner)
    assert ss.solve(iterations(NEVER)[0]).asString() == "Invalid start"
    assert sampler.calls == 0 and planner.solution is None


class NaNSamples(BentGeodesics):
    """One sample in every call has NaN waypoints."""

    def sample(self, *a, **kw):
        x = super().sample(*a, **kw)
        x[0, 20:22] = float("nan")
        return x


@pytest.mark.parametrize("sampler,solves", [(NaNSamples, False), (BentGeodesics, True)])
def test_a_sampler_that_returns_nan_is_one_line_not_a_path(sampler, solves, scene):
    """With a checker that accepts every state and motion, a NaN sample would be accepted (OMPL's
    bounds check passes NaN); it is refused before any judge sees it, in Hybrid.plan as through
    OMPL. The control: the same sampler without the NaN solves."""
    space = Euclidean3()
    problems, scenes = heldout(space, pairs=1)
    p = problems[0]
    hybrid = Hybrid(sampler(space), samples=3, steps=1)
    ss = permissive_problem(space, p.start, p.goal, "accepts-everything", scene)
    ss.setPlanner(LearnedPlanner(ss.getSpaceInformation(), hybrid, scenes[p.env_index]))
    if solves:
        assert ss.solve(iterations(NEVER)[0]).asString() == "Exact solution"
        return
    with pytest.raises(ValueError) as e:
        ss.solve(iterations(NEVER)[0])
    assert "NaN or inf in 1 of 3 samples" in one_line(e)
    with pytest.raises(ValueError) as e:
        hybrid.plan(scenes[p.env_index], p.start, p.goal, np.random.default_rng(0))
    assert "NaN or inf in 1 of 3 samples" in one_line(e)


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
    unset = ob.SpaceInformation(ob.RealVectorStateSpace(3))           # bounds never set: [0, 0]
    for args, kwargs, words in [((si, h, "scene"), {}, "scene must be a lit_symplan Scene"),
                                ((None, h, scene), {}, "si must be an ompl.base.SpaceInformation"),
                                ((ompl_space(Euclidean3()), h, scene), {}, "got RealVectorStateSpace"),
                                ((unset, h, scene), {}, "are [0, 0] (empty: were they set?)"),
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


@pytest.mark.slow
@pytest.mark.parametrize("ompl_state_space,words", [(lambda: se3(-1, 1), "SE3StateSpace"),
                                                    (lambda: box(7, -1, 1), "dimension 7")])
def test_a_shipped_checkpoint_on_another_space_is_one_line(ompl_state_space, words, scene):
    """The shipped point-mass checkpoint itself (not a stand-in) on the rigid body's and the arm's
    spaces; the control: on its own space it is accepted. (slow: loading imports lightning)"""
    from lit_symplan.presets import shipped_checkpoint
    ckpt = shipped_checkpoint("fast_cpu")
    LearnedPlanner(ob.SpaceInformation(ompl_space(Euclidean3())), ckpt, scene)
    with pytest.raises(ValueError) as e:
        LearnedPlanner(ob.SpaceInformation(ompl_state_space()), ckpt, scene)
    assert "the checkpoint plans in r3" in one_line(e) and words in str(e.value)

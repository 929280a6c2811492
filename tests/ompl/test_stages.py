"""The hybrid's stages, one implementation for ``Hybrid.plan`` and the OMPL planner.

``Hybrid.plan`` on fixed seeds gives the record pinned in golden/hybrid_plan.json (written by the
hybrid before its stages became public methods: stage, learned_free, repairs, polished, the
stages timed, clearance, length, roughness and two sums of the path) in every space. Through
OMPL with our checks, the learned planner runs the same stages, repair and polish included, on
RealVectorStateSpace(3), SE3StateSpace and RealVectorStateSpace(7); with a user's own validity
checker and OMPL's motion validator at the SpaceInformation's resolution every candidate is
judged by the user, and the judge changes the result."""
import json
from pathlib import Path

import numpy as np
import pytest
from ompl import geometric as og
from ompl_helpers import NEVER, BentGeodesics, heldout, iterations, ompl_problem

from lit_symplan.geometry.spaces import ArmJoints, Euclidean3, SE3Poses
from lit_symplan.ompl import LearnedPlanner, ompl_space
from lit_symplan.ompl.checkers import path_clearance_fn
from lit_symplan.ompl.states import reader, writer
from lit_symplan.planners import Hybrid

GOLDEN = json.loads((Path(__file__).parent / "golden" / "hybrid_plan.json").read_text())


def _arm_or_skip():
    try:
        import pybullet_data  # noqa: F401
        import pytorch_kinematics  # noqa: F401
        return [pytest.mark.slow]
    except ImportError:
        return [pytest.mark.skip(reason="needs the arm extra")]


# name -> (space, Hybrid settings around BentGeodesics(space, 0.5), held-out envs, pairs)
CASES = {"r3_bent": (Euclidean3(), dict(samples=6, steps=1, repair_from=2), (250, 251, 252), 4),
         "r3_bent_polish": (Euclidean3(), dict(samples=6, steps=1, repair_from=2, polish=3,
                                               select="clearance"), (250, 251, 252), 4),
         "se3_bent": (SE3Poses(), dict(samples=6, steps=1, repair_from=2, polish=3), (251, 252), 3),
         "panda_bent": (ArmJoints(), dict(samples=4, steps=1, repair_from=1, polish=2), (251,), 3)}
PARAMS = [pytest.param("r3_bent"), pytest.param("r3_bent_polish"),
          pytest.param("se3_bent", marks=pytest.mark.slow),       # SE(3) CHOMP repairs: seconds each
          pytest.param("panda_bent", marks=_arm_or_skip())]


def case(name):
    space, settings, envs, pairs = CASES[name]
    problems, scenes = heldout(space, envs=envs, pairs=pairs)
    return space, Hybrid(BentGeodesics(space, 0.5), **settings), problems, scenes


def record(res) -> dict:
    i, P = res.info, np.asarray(res.path)
    w = np.arange(1, P.size + 1, dtype=np.float64).reshape(P.shape)
    return {"stage": i["stage"], "success": bool(res.success), "learned_free": i["learned_free"],
            "repairs": i["repairs"], "polished": i.get("polished"),
            "stage_seconds": sorted(i["stage_seconds"]),
            "clearance": i["clearance"], "length": i["length"], "roughness": i["roughness"],
            "path_sum": float(P.sum()), "path_weighted_sum": float((P * w).sum())}


def mismatches(got: list, want: list) -> list:
    """[(query, key)] where the records differ (floats at 1e-9 relative: another CPU's rounding)."""
    out = []
    for q, (g, w) in enumerate(zip(got, want)):
        for k in w:
            near = isinstance(w[k], float) and g[k] == pytest.approx(w[k], rel=1e-9, abs=1e-12)
            if not (near or g[k] == w[k]):
                out.append((q, k))
    return out + [(len(want), "count")] * (len(got) != len(want))


@pytest.mark.parametrize("name", PARAMS)
def test_hybrid_plan_is_the_pinned_record(name):
    space, hybrid, problems, scenes = case(name)
    got = [record(hybrid.plan(scenes[p.env_index], p.start, p.goal, np.random.default_rng([0, q])))
           for q, p in enumerate(problems)]
    assert mismatches(got, GOLDEN[name]) == []
    assert {r["stage"] for r in got} >= {"learned", "repair"}
    if name == "r3_bent":           # negative control: other seeds are another record
        other = [record(hybrid.plan(scenes[p.env_index], p.start, p.goal, np.random.default_rng([1, q])))
                 for q, p in enumerate(problems)]
        assert mismatches(other, GOLDEN[name])


def test_choose_with_our_check_as_the_judge_is_choose_without_one():
    """The judge is the only difference between plan's stages and OMPL's: given our own dense check
    it chooses what plan chooses, asking it about the candidates in the order of preference."""
    space, hybrid, problems, scenes = case("r3_bent_polish")
    seen = set()
    for q, p in enumerate(problems):
        scene = scenes[p.env_index]
        query = hybrid.query(scene, p.start, p.goal)
        paths = hybrid.learned(query, np.random.default_rng([0, q]))
        asked = []

        def ours(path):
            asked.append(path)
            return hybrid.check(path[None], scene)[0] >= 0
        plain, judged = {}, {}
        a = hybrid.choose(query, paths, info=plain)
        b = hybrid.choose(query, paths, accepts=ours, info=judged)
        assert (a is None) == (b is None)
        if a is not None:
            assert a.stage == b.stage and np.array_equal(a.path, b.path) and a.clearance == b.clearance
            seen.add(a.stage)
        assert {k: v for k, v in judged.items() if k not in ("checked", "stage_seconds")} == {
            k: v for k, v in plain.items() if k != "stage_seconds"}
        assert judged["checked"] == len(asked)
        clearance = hybrid.check(paths, scene)
        order = hybrid.preference(paths, clearance)
        free = [k for k, i in enumerate(order) if clearance[i] >= 0]
        n = free[0] + 1 if free else len(order)              # the learned candidates it was asked about
        assert all(np.array_equal(x, paths[i]) for x, i in zip(asked[:n], order[:n]))
    assert seen >= {"learned", "repair"}


def test_a_judge_that_refuses_everything_leaves_it_to_the_fallback():
    space, hybrid, problems, scenes = case("r3_bent")
    p = problems[0]
    query = hybrid.query(scenes[p.env_index], p.start, p.goal)
    paths = hybrid.learned(query, np.random.default_rng(0))
    info = {}
    assert hybrid.choose(query, paths, accepts=lambda path: False, info=info) is None
    assert hybrid.samples <= info["checked"] <= hybrid.samples + info["repairs"]    # repairs CHOMP calls free
    assert hybrid.choose(query, paths, accepts=lambda path: True).stage == "learned"   # control


def solve_ours(space, scene, p, hybrid, q):
    ss, _ = ompl_problem(space, scene, p)
    planner = LearnedPlanner(ss.getSpaceInformation(), hybrid, scene)
    planner.rng = np.random.default_rng([0, q])
    ss.setPlanner(planner)
    status = ss.solve(iterations(NEVER)[0])
    return ss, planner, status


@pytest.mark.parametrize("name", ["r3_bent", "r3_bent_polish", PARAMS[2], PARAMS[3]])
def test_through_ompl_every_stage_in_every_space_is_the_hybrids(name):
    """Our checks as the user's: the learned, repaired and polished paths through SimpleSetup.solve
    are Hybrid.plan's (the fallback is OMPL's planner, so its path differs)."""
    space, hybrid, problems, scenes = case(name)
    read, stages = reader(space), set()
    for q, p in enumerate(problems):
        scene = scenes[p.env_index]
        ss, planner, status = solve_ours(space, scene, p, hybrid, q)
        res = hybrid.plan(scene, p.start, p.goal, np.random.default_rng([0, q]))
        assert status.asString() == "Exact solution" and ss.getSolutionPath().check()
        stage = planner.info["stage"]
        assert stage == res.info["stage"] and planner.info["learned_free"] == res.info["learned_free"]
        assert planner.info.get("polished") == res.info.get("polished")
        stages.add(stage)
        if stage != "fallback":
            path = ss.getSolutionPath()
            got = np.array([read(path.getState(i)) for i in range(path.getStateCount())])
            np.testing.assert_allclose(got, res.path, atol=1e-12 if space.name != "se3" else 1e-7)
    assert stages >= {"learned", "repair"}


def user_setup(space, scene, p, margin: float):
    """A user's SimpleSetup: their validity checker (our clearance of one state >= margin, a
    stricter robot), OMPL's own discrete motion validator at the SpaceInformation's resolution."""
    ss = og.SimpleSetup(ompl_space(space))
    clearance = path_clearance_fn(space, scene)
    read, write = reader(space), writer(space)
    ss.setStateValidityChecker(lambda s: bool(clearance(read(s)[None]) >= margin))
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(0.002)
    a, b = si.allocState(), si.allocState()
    write(a, p.start)
    write(b, p.goal)
    ss.setStartAndGoalStates(a, b)
    return ss


@pytest.mark.parametrize("name,margin", [("r3_bent_polish", 0.04), pytest.param("se3_bent", 0.005,
                                                                                  marks=pytest.mark.slow),
                                         pytest.param("panda_bent", 0.0075, marks=_arm_or_skip())])
def test_the_users_checker_judges_every_candidate_and_changes_the_result(name, margin):
    space, hybrid, problems, scenes = case(name)
    changed = 0
    for q, p in enumerate(problems):
        scene = scenes[p.env_index]
        ss = user_setup(space, scene, p, margin)
        si = ss.getSpaceInformation()
        planner = LearnedPlanner(si, hybrid, scene, fallback="RRTConnect")
        planner.rng = np.random.default_rng([0, q])
        ss.setPlanner(planner)
        status = ss.solve(iterations(NEVER)[0]).asString()
        res = hybrid.plan(scene, p.start, p.goal, np.random.default_rng([0, q]))
        if status == "Exact solution":
            assert ss.getSolutionPath().check()          # the user's checker and motion validator agree
        else:
            assert status in ("Invalid start", "Invalid goal")
            continue
        theirs = og.PathGeometric(si)
        write = writer(space)
        for x in res.path:
            st = si.allocState()
            write(st, x)
            theirs.append(st)
        if not theirs.check():                           # the hybrid's own path breaks the user's rule
            changed += 1
            sol = planner.solution
            assert sol.shape != res.path.shape or not np.allclose(sol, res.path, atol=1e-7)
    assert changed >= 1

"""The learned planner inside OMPL (its stages in every space: test_stages.py): a stricter user
checker is honoured, the termination condition stops it between stages, the fallback is the
named OMPL planner, and the settings are parameters by name."""
import numpy as np
import pytest
from ompl import base as ob
from ompl import geometric as og
from ompl_helpers import NEVER, BentGeodesics, heldout, iterations, ompl_problem

from lit_symplan.constants import ROBOT_RADIUS
from lit_symplan.geometry.spaces import Euclidean3
from lit_symplan.ompl import LearnedPlanner
from lit_symplan.planners import Hybrid
from lit_symplan.planners.common import as_arrays


def solve(space, scene, problem, hybrid, q, **settings):
    ss, checker = ompl_problem(space, scene, problem)
    planner = LearnedPlanner(ss.getSpaceInformation(), hybrid, scene, **settings)
    planner.rng = np.random.default_rng([0, q])
    ss.setPlanner(planner)
    ptc, _ = iterations(NEVER)
    status = ss.solve(ptc)
    return ss, planner, status


def test_a_stricter_user_checker_is_honoured_and_changes_the_result():
    """The user's own checker (a radius 0.06 larger, OMPL's discrete motion validator): every
    path returned passes it, and some path the hybrid returns with our radius does not."""
    space = Euclidean3()
    problems, scenes = heldout(space, envs=(250, 251), pairs=4)
    hybrid = Hybrid(BentGeodesics(space), samples=8, steps=1)
    changed = 0
    for q, p in enumerate(problems):
        scene = scenes[p.env_index]
        ss = og.SimpleSetup(ob.RealVectorStateSpace(3))
        ss.getStateSpace().setBounds(-1.0, 1.0)
        arr = as_arrays(scene)
        ss.setStateValidityChecker(lambda s, arr=arr: arr.sdf([s[0], s[1], s[2]]) >= ROBOT_RADIUS + 0.06)
        si = ss.getSpaceInformation()
        a, b = si.allocState(), si.allocState()
        for i in range(3):
            a[i], b[i] = float(p.start[i]), float(p.goal[i])
        ss.setStartAndGoalStates(a, b)
        planner = LearnedPlanner(si, hybrid, scene)
        planner.rng = np.random.default_rng([0, q])
        ss.setPlanner(planner)
        status = ss.solve(iterations(NEVER)[0])
        res = hybrid.plan(scene, p.start, p.goal, np.random.default_rng([0, q]))
        theirs = og.PathGeometric(si)
        for x in res.path:
            st = si.allocState()
            for i in range(3):
                st[i] = float(x[i])
            theirs.append(st)
        if status.asString() == "Exact solution":
            assert ss.getSolutionPath().check()
        elif not si.isValid(a) or not si.isValid(b):
            assert status.asString() in ("Invalid start", "Invalid goal")
        if not theirs.check():                        # the hybrid's path breaks the user's rule
            changed += 1
            assert planner.solution is None or not np.array_equal(planner.solution, res.path)
    assert changed >= 1


def test_the_termination_condition_stops_it_between_stages():
    space = Euclidean3()
    problems, scenes = heldout(space, pairs=1)
    p, sampler = problems[0], BentGeodesics(space)
    hybrid = Hybrid(sampler, samples=4, steps=1)
    ss, _ = ompl_problem(space, scenes[p.env_index], p)
    planner = LearnedPlanner(ss.getSpaceInformation(), hybrid, scenes[p.env_index])
    ss.setPlanner(planner)
    ptc, state = iterations(0)                     # true at once: nothing is sampled
    assert ss.solve(ptc).asString() == "Timeout" and sampler.calls == 0 and not ss.haveSolutionPath()
    ptc, state = iterations(1)                     # sampled, then true before the first candidate
    assert ss.solve(ptc).asString() == "Timeout" and sampler.calls == 1
    assert planner.info["checked"] == 0 and "fallback" not in planner.info["stage_seconds"]
    ptc, state = iterations(NEVER)                 # negative control: the same query solves
    assert ss.solve(ptc).asString() == "Exact solution"


class Outside(BentGeodesics):
    """Every interior waypoint outside the bounds: no sample is ever accepted."""

    def sample(self, *a, **kw):
        x = super().sample(*a, **kw)
        x[:, 1:-1, :3] = 3.0
        return x


@pytest.mark.parametrize("fallback", ["RRTConnect", "RRT", "none"])
def test_the_fallback_is_the_named_ompl_planner_on_the_same_space_information(fallback):
    space = Euclidean3()
    problems, scenes = heldout(space, pairs=1)
    p = problems[0]
    hybrid = Hybrid(Outside(space), samples=3, steps=1, repair_from=0)
    ss, planner, status = solve(space, scenes[p.env_index], p, hybrid, 0, fallback=fallback)
    if fallback == "none":
        assert status.asString() == "Timeout" and planner.info["stage"] == "none"
        return
    assert status.asString() == "Exact solution" and planner.info["stage"] == "fallback"
    assert planner.info["checked"] == 3 and ss.getSolutionPath().check()
    assert ss.getSolutionPath().getStateCount() == len(planner.solution)


def test_settings_are_parameters_by_name():
    space = Euclidean3()
    problems, scenes = heldout(space, pairs=1)
    p = problems[0]
    ss, _ = ompl_problem(space, scenes[p.env_index], p)
    planner = LearnedPlanner(ss.getSpaceInformation(), Hybrid(BentGeodesics(space), samples=5, steps=2),
                             scenes[p.env_index], polish=3)
    params = planner.params()
    assert params.getParams() == {"fallback": "RRTConnect", "polish": "3", "repair_from": "3", "samples": "5",
                                  "seed": "0", "select": "shortest", "steps": "2", "temperature": "1.0"}
    assert params.setParam("samples", "4") and planner.hybrid.samples == 4
    assert params.getParam("samples") == "4"
    assert planner.hybrid.polish.iters == 3
    for name, bad in [("samples", "0"), ("samples", "2.5"), ("temperature", "-1"), ("fallback", "Nope"),
                      ("select", "longest"), ("nope", "1")]:
        with pytest.raises(ValueError) as e:
            params.setParam(name, bad)
        assert "\n" not in str(e.value) and name in str(e.value)
    assert planner.hybrid.samples == 4                    # a refused value changes nothing


def test_solves_again_and_clear_forgets_the_solution():
    """The start is read through the planner's input states: reading it with
    ProblemDefinition.getStartState frees it (the wheel's ownership bug) and the second solve
    crashes; here three solves in a row give the same path, and clear() forgets it."""
    space = Euclidean3()
    problems, scenes = heldout(space, pairs=1)
    p = problems[0]
    hybrid = Hybrid(BentGeodesics(space), samples=4, steps=1)
    ss, planner, status = solve(space, scenes[p.env_index], p, hybrid, 0)
    first = planner.solution.copy()
    for _ in range(2):
        planner.rng = np.random.default_rng([0, 0])
        ss.getProblemDefinition().clearSolutionPaths()
        assert ss.solve(iterations(NEVER)[0]).asString() == "Exact solution"
        assert np.array_equal(planner.solution, first)
    data = ob.PlannerData(ss.getSpaceInformation())
    planner.solution_data(data)
    assert data.numVertices() == len(first) and data.numEdges() == len(first) - 1
    assert data.numStartVertices() == 1 and data.numGoalVertices() == 1
    planner.clear()
    assert planner.solution is None
    ss.setup()
    planner.setup()                                  # OMPL's contract: set-up twice, then valid
    planner.checkValidity()

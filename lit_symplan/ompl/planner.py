"""A learned planner as an ``ompl.base.Planner``: the hybrid's stages, judged by the user's
SpaceInformation.

    planner = LearnedPlanner(ss.getSpaceInformation(), "checkpoints/best_cpu.ckpt", scene)
    ss.setPlanner(planner); ss.solve(1.0); ss.getSolutionPath()

``solve(ptc)`` reads the start and the goal through the planner's input states (the valid ones,
as every OMPL planner does), then runs the hybrid's own stages (``Hybrid.choose``, one
implementation with ``Hybrid.plan``) with the user's SpaceInformation as the judge of every
candidate, checking ``ptc`` before each stage and each candidate:

    1. learned   ``samples`` trajectories of 64 waypoints from the model in one call, tried in the
                 hybrid's order of preference ("shortest": by path length, "clearance": by our dense
                 clearance); the first one the user's SpaceInformation accepts (every waypoint
                 inside the bounds, the first valid, every edge passing its motion validator at its
                 own resolution) is returned;
    2. repair    if none is accepted: the space's CHOMP (the point mass's, or ``SpaceCHOMP`` on
                 poses and joint angles) from the ``repair_from`` samples of largest clearance, as the
                 hybrid repairs; the first result CHOMP calls free and the user's SpaceInformation
                 accepts;
    3. fallback  else the OMPL planner named by ``fallback`` (RRTConnect by default) on the same
                 SpaceInformation with the time that remains in ``ptc``; its path as it returns it.

``polish`` (CHOMP iterations, every space) runs the hybrid's polish on a learned or repaired path
and keeps it when the user's SpaceInformation accepts it. The path is added to the problem
definition as an exact solution. With our own checks (``scene_setup``) the user's acceptance is
the evaluator's dense check edge by edge, so stages 1 and 2 return the hybrid's own paths.

Settings (``params()``): samples, steps, temperature, polish, select, repair_from, fallback, seed;
from the Hybrid or the checkpoint's planning defaults when not given. ``rng`` (a numpy Generator,
seeded by ``seed``) drives the learned stage; set it per query to reproduce ``Hybrid.plan``.

Two limits of the wheel's bindings (docs/ompl.md): a Python override of ``getPlannerData``
aborts the process when OMPL calls it (the PlannerData reference cannot be passed to Python), so
this planner keeps the base one (an empty graph; ``solution_data`` fills a PlannerData from
Python); and ``ProblemDefinition.getStartState`` hands the start state's ownership to Python,
which frees it, so the start is read through ``getPlannerInputStates``.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from ompl import base as ob
from ompl import geometric as og

from ..geometry.scene import Scene
from ..planners.hybrid import Hybrid
from .params import NO_FALLBACK, LearnedParams
from .states import check_ompl_space, check_state, reader, writer

DEFAULT_FALLBACK = "RRTConnect"


def _status(kind):
    return ob.PlannerStatus(kind)


def as_hybrid(planner, **kwargs) -> Hybrid:
    """A checkpoint path, a sampler (``lit_symplan.Planner``) or a ``Hybrid`` -> a Hybrid."""
    if isinstance(planner, Hybrid):
        return planner
    if isinstance(planner, (str, Path)):
        return Hybrid.from_checkpoint(planner, **kwargs)
    if callable(getattr(planner, "sample", None)):
        return Hybrid(planner, **kwargs)
    raise ValueError(f"expected a checkpoint path, a lit_symplan Planner or a Hybrid, got "
                     f"{type(planner).__name__}")


class LearnedPlanner(ob.Planner):
    """The hybrid planner of a checkpoint in ``scene``, driven by OMPL (module docstring).

    si: the user's SpaceInformation (its state space must be the checkpoint's: ``states``);
    planner: a checkpoint path, a ``lit_symplan.Planner`` or a ``Hybrid``; scene: the ``Scene``
    the model reads (the obstacles the user's validity checker stands for); settings: any of
    samples, steps, temperature, polish, select, repair_from, fallback, seed."""

    def __init__(self, si, planner, scene, name: str = "lit_symplan", **settings):
        if not isinstance(si, ob.SpaceInformation):
            raise ValueError(f"si must be an ompl.base.SpaceInformation (ss.getSpaceInformation()), got "
                             f"{type(si).__name__}")
        super().__init__(si, name)
        if not isinstance(scene, Scene):
            raise ValueError(f"scene must be a lit_symplan Scene, got {type(scene).__name__}")
        unknown = sorted(set(settings) - {"samples", "steps", "temperature", "polish", "select",
                                          "repair_from", "fallback", "seed"})
        if unknown:
            raise ValueError(f"unknown settings {unknown} (known: samples, steps, temperature, polish, "
                             f"select, repair_from, fallback, seed)")
        base = as_hybrid(planner)
        self.space = base.space
        check_ompl_space(self.space, si.getStateSpace())
        self.scene = scene
        self._base, self.hybrid = base, base
        values = {"samples": base.samples, "steps": base.steps, "temperature": base.temperature,
                  "polish": 0 if base.polish is None else base.polish.iters, "select": base.select,
                  "repair_from": base.repair_from, "fallback": DEFAULT_FALLBACK, "seed": 0}
        values.update(settings)
        self._params = LearnedParams(values, self._configure)
        self._configure(self._params.values())
        self._read, self._write = reader(self.space), writer(self.space)
        self._states = [si.allocState() for _ in range(64)]     # scratch: a candidate's waypoints
        self.solution: np.ndarray | None = None                 # the last solve's path (K, dim)
        self.info: dict = {}                                    # the last solve's stages

    # ------------------------------------------------------------------ settings
    def params(self) -> LearnedParams:
        """The settings by name (OMPL's ParamSet interface: getParam / setParam / getParams)."""
        return self._params

    def _configure(self, v: dict) -> None:
        """Rebuild the hybrid for settings v (ValueError for a combination it refuses)."""
        b = self._base
        same = (v["samples"], v["steps"], v["temperature"], v["select"], v["repair_from"]) == (
            b.samples, b.steps, b.temperature, b.select, b.repair_from) and v["polish"] == (
            0 if b.polish is None else b.polish.iters)
        self.hybrid = b if same else Hybrid(
            b.sampler, samples=v["samples"], steps=v["steps"], select=v["select"],
            repair_from=v["repair_from"],
            repair=b.repair, fallback=b.fallback, guidance=b.guidance, precision=b.precision, rho=b.rho,
            temperature=v["temperature"], polish=v["polish"], repair_stall=b.repair_stall)
        if "seed" not in getattr(self, "_seeded", {}) or self._seeded["seed"] != v["seed"]:
            self.rng = np.random.default_rng(v["seed"])
            self._seeded = {"seed": v["seed"]}
        self.fallback = v["fallback"]

    # ------------------------------------------------------------------ OMPL's contract
    def setup(self) -> None:
        ob.Planner.setup(self)
        check_ompl_space(self.space, self.getSpaceInformation().getStateSpace())

    def checkValidity(self) -> None:
        check_ompl_space(self.space, self.getSpaceInformation().getStateSpace())
        ob.Planner.checkValidity(self)

    def clear(self) -> None:
        ob.Planner.clear(self)
        self.solution, self.info = None, {}

    def solution_data(self, data) -> None:
        """Add the last solution (its waypoints as vertices, start and goal tagged, consecutive
        ones joined) to a PlannerData, which copies the states (see the module docstring)."""
        if self.solution is None:
            return
        si = self.getSpaceInformation()
        states = [si.allocState() for _ in self.solution]
        ids = []
        for i, (s, x) in enumerate(zip(states, self.solution)):
            self._write(s, x)
            v = ob.PlannerDataVertex(s)
            ids.append(data.addStartVertex(v) if i == 0 else data.addGoalVertex(v)
                       if i == len(states) - 1 else data.addVertex(v))
        for a, b in zip(ids[:-1], ids[1:]):
            data.addEdge(a, b)
        data.decoupleFromPlanner()

    # ------------------------------------------------------------------ planning
    def _accepts(self, path: np.ndarray) -> bool:
        """Whether the user's SpaceInformation accepts the polyline (K <= 64, dim): every state
        inside its bounds, the first valid, every edge through its motion validator."""
        si, st = self.getSpaceInformation(), self._states
        for s, x in zip(st, path):
            self._write(s, x)
            if not si.satisfiesBounds(s):
                return False
        if not si.isValid(st[0]):
            return False
        return all(si.checkMotion(st[i], st[i + 1]) for i in range(len(path) - 1))

    def _add_solution(self, path: np.ndarray) -> None:
        si = self.getSpaceInformation()
        pg = og.PathGeometric(si)
        for s, x in zip(self._states, path):
            self._write(s, x)
            pg.append(s)
        self.getProblemDefinition().addSolutionPath(pg, False, 0.0, self.getName())
        self.solution = np.array([self._read(pg.getState(i)) for i in range(pg.getStateCount())])

    def _ends(self):
        """-> (start state, goal state) of the problem (valid ones, as OMPL gives them), or a status."""
        pdef = self.getProblemDefinition()
        if pdef is None:
            raise ValueError("LearnedPlanner.solve: no problem definition set")
        if not isinstance(pdef.getGoal(), ob.GoalSampleableRegion):
            return None, None, _status(ob.PlannerStatus.UNRECOGNIZED_GOAL_TYPE)
        pis = self.getPlannerInputStates()
        pis.restart()                        # a planner of one query per solve: read the ends again
        start = pis.nextStart()
        if start is None:
            return None, None, _status(ob.PlannerStatus.INVALID_START)
        goal = pis.nextGoal()
        if goal is None:
            return None, None, _status(ob.PlannerStatus.INVALID_GOAL)
        return start, goal, None

    def solve(self, ptc):
        t0 = time.perf_counter()
        self.solution, self.info = None, {"stage": "none", "stage_seconds": {}, "checked": 0}
        start_state, goal_state, failed = self._ends()
        if failed is not None:
            return failed
        h = self.hybrid
        # the user's checker has accepted the ends (the planner input states are the valid ones):
        # our dense check's verdict on them (query.why) is not the judge here
        query = h.query(self.scene, check_state("start", self._read(start_state)),
                        check_state("goal", self._read(goal_state)))
        choice = None
        if not ptc():
            t = time.perf_counter()
            choice = h.choose(query, h.learned(query, self.rng), accepts=self._accepts, stop=ptc,
                              info=self.info, t_learned=t)
        if choice is None and ptc():
            return _status(ob.PlannerStatus.TIMEOUT)
        if choice is None:
            return self._fall_back(ptc, start_state, goal_state, t0)
        self._add_solution(choice.path)
        self.info.update(stage=choice.stage, seconds=time.perf_counter() - t0)
        return _status(ob.PlannerStatus.EXACT_SOLUTION)

    def _fall_back(self, ptc, start_state, goal_state, t0):
        if self.fallback == NO_FALLBACK:
            return _status(ob.PlannerStatus.TIMEOUT)
        t = time.perf_counter()
        si = self.getSpaceInformation()
        pdef = ob.ProblemDefinition(si)
        pdef.setStartAndGoalStates(start_state, goal_state)
        fallback = getattr(og, self.fallback)(si)
        fallback.setProblemDefinition(pdef)
        fallback.setup()
        status = fallback.solve(ptc)
        self.info["stage_seconds"]["fallback"] = time.perf_counter() - t
        if not pdef.hasExactSolution():
            return status
        path = og.PathGeometric(pdef.getSolutionPath())
        self.getProblemDefinition().addSolutionPath(path, False, 0.0, self.getName())
        self.solution = np.array([self._read(path.getState(i)) for i in range(path.getStateCount())])
        self.info.update(stage="fallback", seconds=time.perf_counter() - t0)
        return _status(ob.PlannerStatus.EXACT_SOLUTION)

"""RRT-Connect (Kuffner & LaValle 2000) through OMPL 2.x: the only module that imports ``ompl``.

State space: RealVectorStateSpace(3) over [-1, 1]^3. A state is valid when sdf(p) >= rho + margin.
Motions are checked by one compiled conservative-advancement call per edge (an
``ob.MotionValidator`` subclass whose ``checkMotion`` calls ``segment_free``): the robot sphere
advances by sdf - rho along the edge, which OMPL's fixed-resolution discrete check cannot
guarantee (at its default resolution ~2% of paths failed the dense 0.01 check). Planning stops
after ``max_iterations`` checks of its termination condition (``termination``: one per
RRT-Connect iteration, a count, so the same seed gives the same result on an idle or a loaded
machine); a wall-clock ``timeout`` is only a safety net, and its expiry is the failure reason.

Determinism: OMPL's samplers draw seeds from one process-wide seed generator; before every
solve we reseed it (``ompl.util.RNG.setSeed``) from the caller's numpy Generator and build a
fresh planner, so the path is a pure function of (scene, start, goal, rng state).
"""
from __future__ import annotations

import atexit
import gc
import time

import numpy as np

from ..constants import N_WAYPOINTS, ROBOT_RADIUS
from ..geometry.compiled import sdf_point, segment_free
from ..geometry.scene import Scene
from .base import PlanResult
from .common import (
    PLAN_MARGIN,
    SceneArrays,
    as_arrays,
    begin_plan,
    check_rng,
    pin_endpoints,
)
from .resample import resample_uniform

_ompl = None


def _import_ompl():
    """Lazy import (OMPL is heavy and only the classical planners need it)."""
    global _ompl
    if _ompl is None:
        try:
            from ompl import base as ob
            from ompl import geometric as og
            from ompl import util as ou
        except ImportError as e:                                    # pragma: no cover
            raise ImportError("RRT-Connect needs the 'ompl' package (pip install ompl>=2)") from e
        ou.setLogLevel(ou.LOG_NONE)       # reseeding logs an error by design; keep stdout clean
        _ompl = (ob, og, ou)
        atexit.register(_release)
    return _ompl


_LIVE: list = []                          # OMPL objects alive in this process, freed at exit


def _release():
    # Free the OMPL objects before nanobind's own shutdown so it reports no leaks.
    for c in _LIVE:
        c.close()
    _LIVE.clear()
    gc.collect()


MAX_ITERATIONS = 100_000      # ~0.6 s on one core for an unsolvable query; solved ones need < 2,000
SAFETY_TIMEOUT = 10.0         # seconds


def check_budget(max_iterations, timeout) -> None:
    if isinstance(max_iterations, bool) or not isinstance(max_iterations,
                                                          (int, np.integer)) or max_iterations < 1:
        raise ValueError(f"max_iterations must be an integer >= 1, got {max_iterations!r}")
    if not timeout > 0:
        raise ValueError(f"timeout must be positive, got {timeout}")


def check_rrt_options(max_iterations, timeout, range, margin, min_step) -> None:
    """The options every RRT-Connect expert shares (point mass, body, arm), one-line errors."""
    check_budget(max_iterations, timeout)
    if range is not None and range <= 0:
        raise ValueError(f"range must be positive or None, got {range}")
    if margin < 0 or min_step <= 0:
        raise ValueError(f"need margin >= 0 and min_step > 0, got {margin}, {min_step}")


# OMPL planners an expert's escalation may name (``check_escalation``), besides RRT-Connect itself:
# BKPIECE1 grows its trees from the least explored cells of a projection, which gets out of the narrow
# free regions where RRT-Connect's tree from one end stays at a few vertices (docs/arm.md); BIT* samples
# in batches and stops at its first exact solution here.
PLANNERS = ("RRTConnect", "BKPIECE1", "BITstar")
_RANGED = ("RRTConnect", "BKPIECE1")      # the planners with a range (BIT* has none)


def rrt_connect_problem(si, start, goal, range_: float | None, planner: str = "RRTConnect"):
    """An OMPL planner (RRT-Connect unless ``planner`` names another of ``PLANNERS``) set up on
    SpaceInformation si for allocated start / goal states -> (ProblemDefinition, planner);
    ``rrt_connect`` solves it, diagnostics read its planner data."""
    ob, og, _ = _import_ompl()
    if planner not in PLANNERS:
        raise ValueError(f"planner must be one of {PLANNERS}, got {planner!r}")
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(start, goal)
    name, planner = planner, getattr(og, planner)(si)
    if range_ is not None and name in _RANGED:
        planner.setRange(float(range_))
    planner.setProblemDefinition(pdef)
    planner.setup()
    return pdef, planner


def rrt_connect(si, start, goal, range_: float | None, max_iterations: int, timeout: float,
                planner: str = "RRTConnect"):
    """One RRT-Connect solve (or ``planner``'s, one of ``PLANNERS``) on SpaceInformation si between
    allocated states -> (OMPL path or None, status string); shared by the point mass and the rigid
    body (``ompl_se3``). Every planner stops at its first exact solution or at the budget."""
    ob, _, _ = _import_ompl()
    pdef, solver = rrt_connect_problem(si, start, goal, range_, planner)
    ptc, state = termination(ob, max_iterations, timeout)
    if planner != "RRTConnect":               # the asymptotically optimal ones would go on improving
        ptc = ob.plannerOrTerminationCondition(ptc, ob.exactSolnPlannerTerminationCondition(pdef))
    status = solver.solve(ptc)
    if not pdef.hasExactSolution():
        return None, solve_status(status, state, timeout)
    return pdef.getSolutionPath(), status.asString()


def termination(ob, max_iterations: int, timeout: float):
    """-> (PlannerTerminationCondition, state): true after ``max_iterations`` evaluations (the
    deterministic budget) or, as a safety net only, once ``timeout`` seconds have passed;
    ``state["timed_out"]`` says whether the safety net fired."""
    state = {"iterations": 0, "timed_out": False}
    deadline = time.perf_counter() + float(timeout)

    def done() -> bool:
        state["iterations"] += 1
        if state["iterations"] > max_iterations:
            return True
        if time.perf_counter() > deadline:
            state["timed_out"] = True
            return True
        return False

    return ob.PlannerTerminationCondition(done), state


def solve_status(status, state: dict, timeout: float) -> str:
    """OMPL's status, or the safety net's expiry (a load-dependent failure, said as such)."""
    if state["timed_out"]:
        return f"wall-clock safety net of {timeout:g} s expired after {state['iterations']} iterations"
    return status.asString()


def check_attempts(attempts) -> int:
    """The experts' ``attempts`` (RRT-Connect restarts after a failed solve; an int >= 1)."""
    if isinstance(attempts, bool) or not isinstance(attempts, (int, np.integer)) or attempts < 1:
        raise ValueError(f"attempts must be an integer >= 1, got {attempts!r}")
    return int(attempts)


def check_escalation(escalation) -> tuple:
    """The experts' ``escalation``: a sequence of (planner, max_iterations, range) tried in order, each
    once, after every RRT-Connect attempt has failed (``common.rrt_waypoints``); planner one of
    ``PLANNERS``, max_iterations an int >= 1, range > 0 or None (the planner's default). -> a tuple of
    tuples, with a one-line error naming a bad entry."""
    if isinstance(escalation, (str, bytes)):
        raise ValueError(f"escalation must be a sequence of (planner, max_iterations, range), "
                         f"got {escalation!r}")
    out = []
    for e in escalation:
        try:
            name, iters, range_ = e
        except (TypeError, ValueError):
            raise ValueError(f"an escalation step is (planner, max_iterations, range), got {e!r}") from None
        if name not in PLANNERS:
            raise ValueError(f"escalation planner must be one of {PLANNERS}, got {name!r}")
        if isinstance(iters, bool) or not isinstance(iters, (int, np.integer)) or iters < 1:
            raise ValueError(f"escalation max_iterations must be an integer >= 1, got {iters!r}")
        numeric = isinstance(range_, (int, float)) and not isinstance(range_, bool)
        if range_ is not None and not (numeric and np.isfinite(range_) and range_ > 0):
            raise ValueError(f"escalation range must be a finite number > 0 or None, got {range_!r}")
        out.append((str(name), int(iters), None if range_ is None else float(range_)))
    return tuple(out)


def check_shortcut_rounds(rounds) -> int:
    """The experts' ``shortcut_rounds`` (an int >= 0), with a one-line error."""
    if isinstance(rounds, bool) or not isinstance(rounds, (int, np.integer)) or rounds < 0:
        raise ValueError(f"shortcut_rounds must be an integer >= 0, got {rounds!r}")
    return int(rounds)


def simplify(si, path, rounds: int = 1) -> None:
    """OMPL's PathSimplifier on SpaceInformation si, in place: drop vertices, then ``rounds`` x
    (partial shortcuts, drop vertices), then collapse close vertices. Every new edge is checked by
    the path's own motion validator. One round is the experts' default; more rounds straighten the
    parts of a compound state separately (partial shortcutting works per subspace, so an SE(3)
    path's rotations get shortcut apart from its positions: RESULTS.md section 5)."""
    _, og, _ = _import_ompl()
    ps = og.PathSimplifier(si)
    ps.reduceVertices(path)
    for _ in range(rounds):
        ps.partialShortcutPath(path)
        ps.reduceVertices(path)
    ps.collapseCloseVertices(path)


class CheckedSpace:
    """An OMPL state space with our validity and motion checks: the part every context shares.

    space: an OMPL state space with its bounds; valid(state) -> bool; check_motion(a, b) -> bool
    (a continuous edge check); write(state, x) / read(state) -> (dim,) convert between OMPL
    states and numpy. ``solve`` reseeds OMPL, runs ``rrt_connect`` and ``simplify`` (unless
    shortcut_rounds is 0: the raw planner's polyline).
    """

    def __init__(self, space, valid, check_motion, write, read):
        ob, _, _ = _import_ompl()
        si = ob.SpaceInformation(space)

        class _Motion(ob.MotionValidator):
            def checkMotion(self, a, b):
                return check_motion(a, b)

        si.setStateValidityChecker(valid)
        self._mv = _Motion(si)
        si.setMotionValidator(self._mv)
        si.setup()
        self.space, self.si, self.write, self.read = space, si, write, read
        _LIVE.append(self)

    def close(self):
        self.si = self.space = self._mv = None

    def solve(self, start: np.ndarray, goal: np.ndarray, seed: int, max_iterations: int = MAX_ITERATIONS,
              timeout: float = SAFETY_TIMEOUT, range_: float | None = None, shortcut_rounds: int = 1,
              planner: str = "RRTConnect"):
        """-> (polyline (K, dim) or None, status string), solved by ``planner`` (one of ``PLANNERS``).
        Endpoints as OMPL returns them."""
        shortcut_rounds = check_shortcut_rounds(shortcut_rounds)
        _, _, ou = _import_ompl()
        ou.RNG.setSeed(int(seed))
        s, g = self.space.allocState(), self.space.allocState()
        self.write(s, start)
        self.write(g, goal)
        path, status = rrt_connect(self.si, s, g, range_, max_iterations, timeout, planner)
        if path is None:
            return None, status
        if shortcut_rounds:
            simplify(self.si, path, shortcut_rounds)
        return np.stack([self.read(path.getState(i)) for i in range(path.getStateCount())]), status


class OMPLContext:
    """One scene's OMPL space information (validity + motion checking), reused across queries."""

    def __init__(self, arr: SceneArrays, rho: float, min_step: float, range_: float | None):
        ob, og, ou = _import_ompl()
        self.arr, self.range = arr, range_
        # (rho_plan, min_step) read by the callbacks: set per query by ``set_clearance``
        self.params = [float(rho), float(min_step)]        # floats: callbacks must return bool
        full = arr.full
        space = ob.RealVectorStateSpace(3)
        space.setBounds(-1.0, 1.0)
        si = ob.SpaceInformation(space)
        prm = self.params

        def valid(s):
            return sdf_point(s[0], s[1], s[2], *full) >= prm[0]

        class _Motion(ob.MotionValidator):
            def checkMotion(self, a, b):
                return segment_free(a[0], a[1], a[2], b[0], b[1], b[2], prm[0], *full, prm[1])

        si.setStateValidityChecker(valid)
        self._mv = _Motion(si)
        si.setMotionValidator(self._mv)
        si.setup()
        self.space, self.si = space, si
        _LIVE.append(self)

    def close(self):
        self.si = self.space = self._mv = None

    def solve(self, start: np.ndarray, goal: np.ndarray, seed: int, max_iterations: int = MAX_ITERATIONS,
              timeout: float = SAFETY_TIMEOUT):
        """-> (polyline (K, 3) or None, status string)."""
        ob, og, ou = _ompl
        ou.RNG.setSeed(int(seed))
        si = self.si
        s, g = si.allocState(), si.allocState()
        for i in range(3):
            s[i] = float(start[i])
            g[i] = float(goal[i])
        path, status = rrt_connect(si, s, g, self.range, max_iterations, timeout)
        if path is None:
            return None, status
        X = np.array([path.getState(i)[0:3] for i in range(path.getStateCount())], dtype=np.float64)
        return X, status


class RRTConnect:
    """RRT-Connect from OMPL, its polyline resampled to 64 waypoints keeping its vertices.

    Hyper-parameters (defaults): max_iterations 100,000 per query (the budget), timeout 10 s (a
    wall-clock safety net only; its expiry is the failure reason); range None = OMPL's default
    (0.2 x the space's maximum extent, 0.69 here); margin 1e-3 added to rho while planning;
    min_step 1e-3 for the conservative-advancement edge check; shortcut_iters 0 (the raw
    planner; the expert shortcuts separately).
    """

    name = "rrt_connect"

    def __init__(self, max_iterations: int = MAX_ITERATIONS, timeout: float = SAFETY_TIMEOUT,
                 range: float | None = None, margin: float = PLAN_MARGIN, min_step: float = 1e-3,
                 rho: float = ROBOT_RADIUS):
        check_rrt_options(max_iterations, timeout, range, margin, min_step)
        self.max_iterations, self.timeout = int(max_iterations), float(timeout)
        self.range, self.margin, self.min_step, self.rho = range, margin, min_step, rho
        self._ctx: tuple | None = None

    def context(self, scene) -> OMPLContext:
        """The OMPL set-up for this scene (cached for the last scene seen)."""
        if self._ctx is None or self._ctx[0] is not scene:
            self._ctx = (scene,
                         OMPLContext(as_arrays(scene), self.rho + self.margin, self.min_step, self.range))
        return self._ctx[1]

    def solve_polyline(self, scene, start, goal, rng: np.random.Generator):
        """-> (raw OMPL polyline (K, 3) with exact endpoints, or None; status string).

        The planning margin shrinks to the ends' own clearance when they lie closer than
        ``margin`` to an obstacle (held-out ends only guarantee sdf >= rho), and the advancement
        floor to twice it, so the dense check's worst case (floor / 2 below) stays >= 0. Ends that
        are not valid at all fail at once: OMPL would wait for a valid goal until its budget ends.
        """
        ctx = self.context(scene)
        seed = int(check_rng(rng).integers(1, 2**31 - 1))
        m = min(self.margin, min(ctx.arr.sdf(start), ctx.arr.sdf(goal)) - self.rho)
        if m < 0:
            return None, "start or goal in collision"
        ctx.params[0] = float(self.rho + m)
        ctx.params[1] = float(self.min_step if m >= self.min_step / 2 else max(2 * m, 1e-6))
        X, status = ctx.solve(start, goal, seed, self.max_iterations, self.timeout)
        if X is not None:
            X = pin_endpoints(X, start, goal)
        return X, status

    def plan(self, scene: Scene, start, goal, rng: np.random.Generator) -> PlanResult:
        t0, start, goal, arr, failed = begin_plan(scene, start, goal, self.rho)
        if failed:
            return failed
        X, status = self.solve_polyline(scene, start, goal, rng)
        if X is None:
            return PlanResult(None, False, f"no exact solution ({status})", time.perf_counter() - t0)
        path = resample_uniform(X, N_WAYPOINTS, keep_vertices=len(X) <= N_WAYPOINTS)
        path = pin_endpoints(path, start, goal)
        clr = arr.clearance(path, rho=self.rho)
        ok = clr >= 0
        return PlanResult(path, ok, "" if ok else "resampled path collides", time.perf_counter() - t0,
                          {"vertices": len(X), "clearance": clr})

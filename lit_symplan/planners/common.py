"""Shared helpers of the classical planners: query checks, scene arrays, the dense check.

Every planner plans against ``rho + margin`` (a small safety margin, default 1e-3) and then
judges its output with the project's dense check (polyline resampled at SPACING, clearance =
min sdf - rho >= 0), so a plan that is valid to the planner's own resolution is also valid to
the evaluator's.
"""
from __future__ import annotations

import time

import numpy as np
import torch

from ..constants import N_WAYPOINTS, ROBOT_RADIUS, SPACING
from ..geometry.compiled import _path_min_sdf, scene_arrays, sdf_point
from ..geometry.scene import Scene
from ..geometry.spaces import Euclidean3

PLAN_MARGIN = 1e-3        # planners keep sdf >= rho + PLAN_MARGIN; the dense check uses rho
R3 = Euclidean3()


class SceneArrays:
    """A scene as the float64 arrays the numba kernels take, plus the primitive counts."""

    def __init__(self, scene: Scene):
        if not isinstance(scene, Scene):
            raise ValueError(f"expected a Scene, got {type(scene).__name__}")
        self.arrays = scene_arrays(scene)                       # (sc, sr, bc, bh, br)
        self.ns = int(self.arrays[1].shape[0])
        self.nb = int(self.arrays[3].shape[0])

    @property
    def full(self):
        """(sc, sr, bc, bh, br, ns, nb): the argument tail of ``sdf_point``-style kernels."""
        return self.arrays + (self.ns, self.nb)

    def sdf(self, p) -> float:
        return float(sdf_point(float(p[0]), float(p[1]), float(p[2]), *self.full))

    def clearance(self, path: np.ndarray, spacing: float = SPACING, rho: float = ROBOT_RADIUS) -> float:
        """Dense clearance of one path (K, 3): min over the SPACING-resampled polyline of sdf - rho."""
        P = np.ascontiguousarray(path, dtype=np.float64)
        return float(_path_min_sdf(P, float(spacing), *self.full, -np.inf)) - rho


def as_arrays(scene) -> SceneArrays:
    return scene if isinstance(scene, SceneArrays) else SceneArrays(scene)


def check_endpoints(start, goal) -> tuple[np.ndarray, np.ndarray]:
    """start, goal -> float64 (3,) arrays; ValueError naming the bad value otherwise."""
    out = []
    for name, v in (("start", start), ("goal", goal)):
        a = np.asarray(v, dtype=np.float64)
        if a.shape != (3,):
            raise ValueError(f"{name} must have shape (3,), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name} must be finite, got {a}")
        out.append(a.copy())
    return out[0], out[1]


def check_rng(rng) -> np.random.Generator:
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    return rng


def pin_endpoints(path: np.ndarray, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """Copy to float64 and make path[0] == start, path[-1] == goal exactly."""
    p = np.array(path, dtype=np.float64, copy=True)
    p[0] = start
    p[-1] = goal
    return p


def ends_margin(margin: float, ends_clearance: float) -> float:
    """The planning margin a query's ends allow: ``margin`` halved until the ends' clearance
    admits it, 0 once it would fall below ``PLAN_MARGIN``. Halving (not the ends' clearance
    itself) keeps one OMPL set-up per rung; with the default margin (PLAN_MARGIN) an end closer
    than it means 0, as before."""
    m = float(margin)
    while m > ends_clearance:
        if m / 2 < PLAN_MARGIN:
            return 0.0
        m /= 2
    return m


def rrt_waypoints(ctx, start, goal, rng: np.random.Generator, planner, resample, info: dict, t0: float):
    """An OMPL context's shortcut RRT-Connect path as N_WAYPOINTS waypoints: ``ctx.solve`` with the
    planner's iteration / time / range options, the ends pinned, more vertices than waypoints
    refused, then ``resample(X)`` (keeping the vertices) with the ends pinned again. Returns
    (waypoints, None) or (None, the failed PlanResult); ``info`` gains the vertex count.

    A failed solve is restarted from fresh trees ``planner.attempts - 1`` more times (RRT-Connect's
    time to a solution is heavy-tailed, so restarts solve what one long run does not); each attempt's
    OMPL seed is the next draw from ``rng``, so a query solved at attempt k ends identically whatever
    the number of attempts allowed. ``info["attempts"]`` says how many were used.

    A planner with an ``escalation`` (``ompl_rrt.check_escalation``: (OMPL planner, max_iterations,
    range) steps) then tries each step once, in order, on the same terms (the next rng draw as its
    seed, the same checks); ``info["planner"]`` names the one that solved. The RRT-Connect attempts
    come first, so a query they solve ends as it does without the escalation."""
    from .base import PlanResult
    attempts = planner.attempts
    steps = [("RRTConnect", planner.max_iterations, planner.range)] * attempts + list(
        getattr(planner, "escalation", ()))
    for attempt, (name, iterations, range_) in enumerate(steps, 1):
        X, status = ctx.solve(start, goal, int(rng.integers(1, 2**31 - 1)), iterations,
                              planner.timeout, range_, planner.shortcut_rounds, name)
        if X is not None:
            break
    info["attempts"] = attempt
    if len(steps) > attempts:
        info["planner"] = name
    if X is None:
        tries = f" in {len(steps)} attempts" if len(steps) > 1 else ""
        return None, PlanResult(None, False, f"no exact solution ({status}){tries}", time.perf_counter() - t0,
                                dict(info))
    X = pin_endpoints(X, start, goal)
    info["vertices"] = len(X)
    if len(X) > N_WAYPOINTS:
        return None, PlanResult(None, False, f"shortcut path has {len(X)} > {N_WAYPOINTS} vertices",
                                time.perf_counter() - t0, info)
    return pin_endpoints(resample(X), start, goal), None


def begin_plan(scene, start, goal, rho: float):
    """A query's common start: -> (t0, start, goal, scene arrays, the failed PlanResult when an end
    is in collision, else None)."""
    from .base import PlanResult
    t0 = time.perf_counter()
    start, goal = check_endpoints(start, goal)
    arr = as_arrays(scene)
    why = endpoint_failure(arr, start, goal, rho)
    return t0, start, goal, arr, PlanResult(None, False, why, time.perf_counter() - t0) if why else None


def endpoint_failure(arr: SceneArrays, start, goal, rho: float = ROBOT_RADIUS) -> str:
    """'' when both ends are free for the robot sphere, else the reason."""
    if arr.sdf(start) < rho:
        return "start in collision"
    if arr.sdf(goal) < rho:
        return "goal in collision"
    return ""


def straight_line(start: np.ndarray, goal: np.ndarray, n: int = N_WAYPOINTS) -> np.ndarray:
    """(n, 3) evenly spaced points from start to goal, endpoints exact: the point mass's
    ``geodesic`` (float64 numpy in and out)."""
    ends = [torch.as_tensor(np.asarray(x, np.float64))[None] for x in (start, goal)]
    return R3.geodesic(*ends, n)[0].numpy()

"""The expert pipeline of the paper (Sec. "Setup and Calibration"):

    RRT-Connect (OMPL) -> random shortcutting -> uniform arc-length resampling to 64 waypoints
    -> CHOMP refinement -> keep only results that pass the dense collision check.

A failed attempt (no RRT solution in time, or a refinement that never passes the dense check)
is retried with fresh randomness up to ``attempts`` times. ``plan_many`` produces several
independent expert paths for one query while reusing the scene's OMPL set-up, which is how the
dataset generator calls it (15 runs per start-goal pair).
"""
from __future__ import annotations

import time

import numpy as np

from ..constants import N_WAYPOINTS, ROBOT_RADIUS
from ..geometry.scene import Scene
from .base import PlanResult
from .chomp import CHOMP
from .common import as_arrays, check_endpoints, check_rng, endpoint_failure, pin_endpoints
from .ompl_rrt import RRTConnect, check_attempts
from .resample import resample_uniform
from .shortcut import DEFAULT_ITERS, shortcut


def default_refiner() -> CHOMP:
    """CHOMP as a refiner: a fixed 60 iterations from a free path, wider obstacle margin (eps 0.1)
    and stronger smoothing than the planner setting; the latest iterate passing the dense check
    (checked every 5 iterations) is kept."""
    return CHOMP(iters=60, eta=5.0, lam=0.2, eps=0.1, max_step=0.01, check_every=5, stop_when_free=False)


class Expert:
    """Hyper-parameters (defaults): RRTConnect() (100,000 iterations, a 10 s
    wall-clock safety net), shortcut_iters 64, the CHOMP
    refiner of ``default_refiner``, attempts 3 per path."""

    name = "expert"

    def __init__(self, rrt: RRTConnect | None = None, shortcut_iters: int = DEFAULT_ITERS,
                 refiner: CHOMP | None = None, attempts: int = 3, rho: float = ROBOT_RADIUS):
        if shortcut_iters < 0:
            raise ValueError(f"shortcut_iters must be >= 0, got {shortcut_iters}")
        self.rrt = RRTConnect(rho=rho) if rrt is None else rrt
        self.refiner = default_refiner() if refiner is None else refiner
        self.shortcut_iters, self.rho = int(shortcut_iters), float(rho)
        self.attempts = check_attempts(attempts)

    def plan(self, scene: Scene, start, goal, rng: np.random.Generator) -> PlanResult:
        return self.plan_many(scene, start, goal, 1, rng)[0]

    def plan_many(self, scene: Scene, start, goal, n: int, rng: np.random.Generator) -> list[PlanResult]:
        """n independent expert runs for one query -> n PlanResults (each timed on its own)."""
        if int(n) != n or n < 1:
            raise ValueError(f"n must be a positive integer, got {n}")
        start, goal = check_endpoints(start, goal)
        check_rng(rng)
        t0 = time.perf_counter()
        arr = as_arrays(scene)
        why = endpoint_failure(arr, start, goal, self.rho)
        if why:
            return [PlanResult(None, False, why, time.perf_counter() - t0) for _ in range(int(n))]
        self.rrt.context(arr)                 # build the OMPL set-up once for all n runs
        setup = time.perf_counter() - t0
        out = []
        for k in range(int(n)):
            r = self._one(arr, start, goal, rng)
            if k == 0:
                r.seconds += setup
            out.append(r)
        return out

    def _one(self, arr, start, goal, rng) -> PlanResult:
        t0 = time.perf_counter()
        reason = ""
        for attempt in range(self.attempts):
            X, status = self.rrt.solve_polyline(arr, start, goal, rng)
            if X is None:
                reason = f"rrt-connect: no exact solution ({status})"
                continue
            X = shortcut(X, arr, rng, self.shortcut_iters)
            P = pin_endpoints(resample_uniform(X, N_WAYPOINTS), start, goal)
            r = self.refiner.refine(P, arr)
            if not r.free:
                reason = "chomp refinement never passed the dense check"
                continue
            path = pin_endpoints(r.path, start, goal)
            clr = arr.clearance(path, rho=self.rho)
            assert clr >= 0, clr               # the refiner only returns densely checked iterates
            return PlanResult(path, True, "", time.perf_counter() - t0,
                              {"attempts": attempt + 1, "clearance": clr, "rrt_vertices": len(X)})
        return PlanResult(None, False, reason, time.perf_counter() - t0, {"attempts": self.attempts})

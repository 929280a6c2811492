"""CHOMP (Zucker et al. 2013): covariant functional-gradient trajectory optimisation.

The maths and the compiled loop are in ``chomp_kernel.py``. As a planner it starts from the
straight line and succeeds when an iterate passes the dense collision check; as the expert's
refinement step (``refine``) it starts from a collision-free path and pushes it away from the
obstacles while smoothing it, returning the latest iterate that passes the dense check.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..constants import N_WAYPOINTS, ROBOT_RADIUS, SPACING
from ..geometry.scene import Scene
from .base import PlanResult
from .chomp_kernel import chomp_kernel, chomp_objective_kernel
from .common import as_arrays, begin_plan, straight_line

_AINV: dict[int, np.ndarray] = {}


def smoothness_metric_inverse(n_interior: int) -> np.ndarray:
    """A^{-1} for A = tridiag(-1, 2, -1) of size n: closed form min(i,j)(n+1-max(i,j))/(n+1)."""
    if n_interior not in _AINV:
        i = np.arange(1, n_interior + 1)
        lo, hi = np.minimum.outer(i, i), np.maximum.outer(i, i)
        _AINV[n_interior] = np.ascontiguousarray(lo * (n_interior + 1 - hi) / (n_interior + 1.0))
    return _AINV[n_interior]


def check_chomp_options(counts: dict, least: int, eta, eps, max_step, spacing, lam) -> None:
    """The options every CHOMP shares (point mass, arm), one-line errors: ``counts`` integers of
    at least ``least``, the step sizes and spacing positive, the smoothness weight ``lam`` >= 0."""
    kind = "positive" if least == 1 else "non-negative"
    for name, v in counts.items():
        if int(v) != v or v < least:
            raise ValueError(f"{name} must be a {kind} integer, got {v}")
    for name, v in (("eta", eta), ("eps", eps), ("max_step", max_step), ("spacing", spacing)):
        if not v > 0:
            raise ValueError(f"{name} must be positive, got {v}")
    if lam < 0:
        raise ValueError(f"lam must be >= 0, got {lam}")


@dataclass
class CHOMPResult:
    path: np.ndarray          # (N, 3) the returned iterate (the latest free one if any, else the last)
    free: bool
    iters: int
    objective: np.ndarray     # (iters + 1,) U per iteration (NaN where not tracked)


class CHOMP:
    """CHOMP planner / refiner. Hyper-parameters (defaults tuned on held-out envs 250-259):

    iters 300, eta 5 (step regulariser), lam 0.05 (smoothness weight; lam/eta = 1% of the
    smoothness residual removed per step), eps 0.08 (obstacle cost reaches zero at clearance eps),
    max_step 0.02 (largest waypoint move per step), check_every 5 (dense-check period),
    stop_when_free True with min_iters 0 (the planner stops at the first free iterate),
    cull_every 5 (exact obstacle culling period; 0 disables it), stall_iters 0 and stall_tol 5e-4
    (give up early, at a check, once the deepest penetration of the waypoints and midpoints has
    risen by at most stall_tol over the last stall_iters iterations while still negative; 0: never,
    every run as before: ``chomp_kernel``), objective_ends True (the result's objective at the first
    and last iterate; False: NaN there too unless tracked, two evaluations saved for a caller that
    reads none, the iterates the same).
    """

    name = "chomp"

    def __init__(self, iters: int = 300, eta: float = 5.0, lam: float = 0.05, eps: float = 0.08,
                 max_step: float = 0.02, check_every: int = 5, stop_when_free: bool = True,
                 min_iters: int = 0, rho: float = ROBOT_RADIUS, spacing: float = SPACING,
                 cull_every: int = 5, stall_iters: int = 0, stall_tol: float = 5e-4,
                 objective_ends: bool = True):
        check_chomp_options({"iters": iters, "check_every": check_every, "min_iters": min_iters,
                             "cull_every": cull_every, "stall_iters": stall_iters}, 0, eta=eta, eps=eps,
                            max_step=max_step, spacing=spacing, lam=lam)
        if not stall_tol >= 0:
            raise ValueError(f"stall_tol must be >= 0, got {stall_tol}")
        self.stall_iters, self.stall_tol = int(stall_iters), float(stall_tol)
        self.objective_ends = bool(objective_ends)
        self.iters, self.eta, self.lam, self.eps = int(iters), float(eta), float(lam), float(eps)
        self.max_step, self.check_every = float(max_step), int(check_every)
        self.stop_when_free, self.min_iters = bool(stop_when_free), int(min_iters)
        self.rho, self.spacing, self.cull_every = float(rho), float(spacing), int(cull_every)

    def objective(self, path, scene) -> float:
        """The CHOMP objective U(path) (see chomp_kernel) that the iterations lower."""
        P = np.ascontiguousarray(path, dtype=np.float64)
        return float(chomp_objective_kernel(P, self.lam, self.eps, self.rho, *as_arrays(scene).full))

    def optimize(self, path, scene, track: bool = False, stall_iters: int | None = None,
                 stall_tol: float | None = None) -> CHOMPResult:
        """Run CHOMP from ``path`` (N, 3), endpoints fixed; ``stall_iters``, ``stall_tol``: this
        run's (default the CHOMP's own)."""
        P = np.ascontiguousarray(path, dtype=np.float64)
        if P.ndim != 2 or P.shape[1] != 3 or P.shape[0] < 3:
            raise ValueError(f"path must have shape (N>=3, 3), got {P.shape}")
        arr = as_arrays(scene)
        stall = self.stall_iters if stall_iters is None else int(stall_iters)
        tol = self.stall_tol if stall_tol is None else float(stall_tol)
        X, Xfree, found, done, obj = chomp_kernel(
            P, smoothness_metric_inverse(P.shape[0] - 2), self.iters, self.eta, self.lam, self.eps,
            self.rho, self.max_step, self.check_every, self.stop_when_free, self.min_iters,
            self.spacing, 2 if track else int(self.objective_ends), self.cull_every, stall, tol, *arr.full)
        out = Xfree if found else X
        out[0], out[-1] = P[0], P[-1]
        return CHOMPResult(out, bool(found), int(done), obj)

    refine = optimize

    def plan(self, scene: Scene, start, goal, rng: np.random.Generator | None = None) -> PlanResult:
        """From the straight line; deterministic (rng unused)."""
        t0, start, goal, arr, failed = begin_plan(scene, start, goal, self.rho)
        if failed:
            return failed
        r = self.optimize(straight_line(start, goal, N_WAYPOINTS), arr)
        clr = arr.clearance(r.path, self.spacing, self.rho)
        ok = clr >= 0
        return PlanResult(r.path, ok, "" if ok else f"still colliding after {r.iters} iterations",
                          time.perf_counter() - t0, {"iters": r.iters, "clearance": clr})

"""CHOMP (Zucker et al. 2013) in a state space's own coordinates: one implementation for every
``StateSpace`` through its exponential map and its body (the arm's joint angles, a pose's
tangent (v, omega); the point mass keeps its compiled arc-length form, ``planners.chomp``).

Waypoints x_0..x_{N-1}, the N-2 interior ones moving, dt = 1 / (N - 1), everything per interior
waypoint in the tangent at x_i:

  smoothness  grad_i F_s = -(log_{x_i} x_{i-1} + log_{x_i} x_{i+1}) / dt   ((A xi + b) / dt on a
              linear space, A = tridiag(-1, 2, -1))
  obstacle    F_o = dt sum_i [ sum_k c(sdf(p_k(x_i)) - r_k) + the robot's self cost ]
              with p_k the body points of ``StateSpace.body_points`` (radius r_k), c CHOMP's
              hinge-quadratic cost (``geometry.point_costs``, zero beyond eps), carried to the
              tangent by ``StateSpace.pull_back`` (``StateSpace.collision_cost``); the arm adds
              its self pairs; with ``midpoints`` the geodesic midpoints count too,
              each one's gradient split equally onto its two waypoints
  update      D = (dt / eta) A^{-1} (grad F_o + lam grad F_s), each row scaled to at most
              ``max_step`` (tangent norm), x_i <- clamp(exp_{x_i}(-D_i)) (the arm's joint limits)

As a planner it starts from the space's geodesic (straight joint-space interpolation for the
arm) and succeeds at the first iterate that passes the space's dense check, checked every
``check_every`` iterations; as a repair or polish (``optimize``) it starts from a given path.
Deterministic (no rng). ``chomp_for(space)`` / ``polish_for(space, n)`` give the settings the
hybrid uses in each space.
"""
from __future__ import annotations

import time

import numpy as np
import torch

from ..constants import N_WAYPOINTS, ROBOT_RADIUS, SPACING
from ..geometry.compiled import batched_scene_arrays
from ..geometry.point_costs import CHOMP_COST
from ..geometry.scene import Scene
from ..geometry.spaces import StateSpace
from .base import PlanResult
from .chomp import CHOMPResult, check_chomp_options, smoothness_metric_inverse


class SpaceCHOMP:
    """CHOMP in ``space`` (module docstring). Hyper-parameters (defaults, the arm's planner
    setting, ``planners.arm_chomp``): iters 300, eta 0.1, lam 0.05, eps 0.15, max_step 0.1
    (tangent norm per waypoint and step), check_every 5 (0: never check inside, the caller
    does), stop_when_free True (else run every iteration and return the last iterate, or the
    latest free one checked), midpoints False, rho (the body's radius where the space uses it),
    patience 0 (off; N: stop a run that is still colliding once N checks in a row have not
    raised the best clearance seen by ``min_gain``, 1e-3: a repair that has stalled in
    collision; counted in checks, never on the clock, so the result does not depend on the load)."""

    name = "chomp"

    def __init__(self, space: StateSpace, iters: int = 300, eta: float = 0.1, lam: float = 0.05,
                 eps: float = 0.15, max_step: float = 0.1, check_every: int = 5, stop_when_free: bool = True,
                 midpoints: bool = False, rho: float = ROBOT_RADIUS, spacing: float = SPACING,
                 patience: int = 0, min_gain: float = 1e-3):
        if not isinstance(space, StateSpace):
            raise ValueError(f"space must be a StateSpace, got {type(space).__name__}")
        check_chomp_options({"iters": iters, "check_every": check_every, "patience": patience}, 0, eta=eta,
                            eps=eps, max_step=max_step, spacing=spacing, lam=lam)
        if patience and not check_every:
            raise ValueError("patience counts the dense checks: it needs check_every > 0")
        if not min_gain >= 0:
            raise ValueError(f"min_gain must be >= 0, got {min_gain}")
        self.patience, self.min_gain = int(patience), float(min_gain)
        self.space = space
        self.iters, self.eta, self.lam, self.eps = int(iters), float(eta), float(lam), float(eps)
        self.max_step, self.check_every, self.spacing = float(max_step), int(check_every), float(spacing)
        self.stop_when_free, self.midpoints, self.rho = bool(stop_when_free), bool(midpoints), float(rho)

    def __repr__(self) -> str:
        return (f"SpaceCHOMP({self.space!r}, iters={self.iters}, eta={self.eta:g}, lam={self.lam:g}, "
                f"eps={self.eps:g}, max_step={self.max_step:g})")

    # ------------------------------------------------------------------ the pieces
    def obstacle_gradient(self, X: np.ndarray, arrays) -> tuple[float, np.ndarray]:
        """F_o / dt and its gradient (N-2, tangent_dim) at the interior waypoints of X (N, dim)
        (``StateSpace.collision_cost``, the robot's self cost included)."""
        sp = self.space
        states = X[1:-1]
        if self.midpoints:
            t = torch.as_tensor(X)
            states = np.concatenate([states, sp.interpolate(t[:-1], t[1:], t.new_tensor(0.5)).numpy()])
        cost, g = sp.collision_cost(states[None], arrays, CHOMP_COST, self.eps, rho=self.rho,
                                    self_eps=self.eps)
        g = g[0]
        n = len(X) - 2
        out = g[:n].copy()
        if self.midpoints:                       # midpoint j lies between waypoints j and j + 1
            gm = 0.5 * g[n:]
            out += gm[:-1] + gm[1:]
        return float(cost.sum()), out

    def smoothness_gradient(self, X: np.ndarray) -> np.ndarray:
        """(N-2, tangent_dim): -(log_{x_i} x_{i-1} + log_{x_i} x_{i+1}) / dt."""
        dt = 1.0 / (len(X) - 1)
        t = torch.as_tensor(X)
        mid = t[1:-1]
        return -(self.space.logmap(mid, t[:-2]) + self.space.logmap(mid, t[2:])).numpy() / dt

    def step(self, X: np.ndarray, arrays) -> np.ndarray:
        """One covariant step: the new path (N, dim), endpoints kept."""
        dt = 1.0 / (len(X) - 1)
        _, go = self.obstacle_gradient(X, arrays)
        G = dt * go + self.lam * self.smoothness_gradient(X)
        D = (dt / self.eta) * (smoothness_metric_inverse(len(X) - 2) @ G)
        n = np.linalg.norm(D, axis=1, keepdims=True)
        D = D * np.where(n > self.max_step, self.max_step / np.maximum(n, 1e-300), 1.0)
        out = X.copy()
        out[1:-1] = self.space.clamp(self.space.expmap(torch.as_tensor(X[1:-1]), torch.as_tensor(-D)).numpy())
        return out

    def clearance(self, X: np.ndarray, scene: Scene) -> float:
        """The space's dense check of one path (N, dim)."""
        return float(self.space.clearance(X[None], np.zeros(1, np.int64), Scene.stack([scene]),
                                          spacing=self.spacing, rho=self.rho)[0])

    # ------------------------------------------------------------------ planner / refiner
    def optimize(self, path, scene: Scene) -> CHOMPResult:
        """Run from ``path`` (N, dim), endpoints fixed -> the first free iterate when
        ``stop_when_free`` (else the last iterate, or the latest free one the checks saw)."""
        sp = self.space
        X = np.array(path, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != sp.dim or X.shape[0] < 3:
            raise ValueError(f"path must have shape (N>=3, {sp.dim}), got {X.shape}")
        if not isinstance(scene, Scene):
            raise ValueError(f"expected a Scene, got {type(scene).__name__}")
        scene = scene.to_numpy()
        arrays = batched_scene_arrays(Scene.stack([scene]))
        free_path, it = None, 0
        best, stalled = -np.inf, 0               # the best clearance checked; checks since it rose
        if self.check_every:
            best = self.clearance(X, scene)
            if best >= 0:
                free_path = X.copy()
        while it < self.iters and not (self.stop_when_free and free_path is not None):
            X = self.step(X, arrays)
            it += 1
            if self.check_every and (it % self.check_every == 0 or it == self.iters):
                c = self.clearance(X, scene)
                if c >= 0:
                    free_path = X.copy()
                elif self.patience and free_path is None:
                    stalled = 0 if c > best + self.min_gain else stalled + 1
                    best = max(best, c)
                    if stalled >= self.patience:
                        break
        out = free_path if free_path is not None else X
        return CHOMPResult(out, free_path is not None, it, np.full(it + 1, np.nan))

    refine = optimize

    def plan(self, scene: Scene, start, goal, rng: np.random.Generator | None = None) -> PlanResult:
        """From the space's geodesic; deterministic (rng unused)."""
        t0 = time.perf_counter()
        sp = self.space
        ends = []
        for nm, v in (("start", start), ("goal", goal)):
            a = np.array(v, dtype=np.float64)
            if a.shape != (sp.dim,):
                raise ValueError(f"{nm} must have shape ({sp.dim},), got {a.shape}")
            sp.check(nm, a)
            ends.append(a)
        s = scene.to_numpy()
        c = sp.clearance(np.stack(ends)[:, None], np.zeros(2, np.int64), Scene.stack([s]), rho=self.rho)
        if c.min() < 0:
            return PlanResult(None, False, "start in collision" if c[0] < 0 else "goal in collision",
                              time.perf_counter() - t0)
        line = sp.geodesic(torch.as_tensor(ends[0])[None], torch.as_tensor(ends[1])[None], N_WAYPOINTS)[0]
        r = self.optimize(line.numpy(), s)
        clr = self.clearance(r.path, s)
        ok = clr >= 0
        return PlanResult(r.path, ok, "" if ok else f"still colliding after {r.iters} iterations",
                          time.perf_counter() - t0, {"iters": r.iters, "clearance": clr})


# Each space's settings for the hybrid. The arm's repair: its CHOMP planner's setting (chosen on envs
# 250-252, planners.arm_chomp) with patience 10 and max_step 0.02, both chosen on the trained arm
# model's guided samples (8 x 8, w 1) of the seen envs 20-29. Patience: 1 of 75 repairs freed its path
# (at iteration 5), the other 74 ran all 300 iterations still colliding, their clearance flat after
# ~50; patience 10 stops those at 58 iterations on average and keeps the success (20 freed no more).
# max_step: of the 31 queries with no free sample, 0.1 rad (the planner's, which starts from a straight
# line) frees 3, 0.05 3, 0.02 7, 0.01 7 (eps 0.05, eta 1, lam 0 freed 3-6). Its polish and every pose
# setting are untuned first choices (the point mass's CHOMP values where the units agree: metres).
REPAIR = {"panda": dict(eta=0.1, lam=0.05, eps=0.15, max_step=0.02, patience=10),
          "se3": dict(eta=5.0, lam=0.05, eps=0.08, max_step=0.02, midpoints=True)}
POLISH = {"panda": dict(eta=0.1, lam=0.2, eps=0.2, max_step=0.05),
          "se3": dict(eta=5.0, lam=0.2, eps=0.15, max_step=0.01, midpoints=True)}


def chomp_for(space: StateSpace, rho: float = ROBOT_RADIUS, **overrides) -> SpaceCHOMP:
    """The space's repair CHOMP (300 iterations, stop at the first free iterate; the arm's also
    once stalled in collision, ``REPAIR``)."""
    return SpaceCHOMP(space, rho=rho, **{**REPAIR.get(space.name, {}), **overrides})


def polish_for(space: StateSpace, iters: int, rho: float = ROBOT_RADIUS) -> SpaceCHOMP:
    """The space's polish: ``iters`` iterations at a wider margin, no checks inside (the hybrid
    checks the result once and keeps it only when free)."""
    return SpaceCHOMP(space, iters=iters, check_every=0, stop_when_free=False, rho=rho,
                      **POLISH.get(space.name, {}))

"""CHOMP (Zucker et al. 2013) in the Panda's joint space, with the sphere-SDF cost.

Waypoints q_0..q_{N-1} (N, 7), the N-2 interior ones xi, dt = 1 / (N - 1):

  smoothness  F_s = 1/(2 dt) sum_i |q_{i+1} - q_i|^2,   grad = (A xi + b) / dt,  A = tridiag(-1, 2, -1)
  obstacle    F_o = dt sum_i [ sum_{s moving} c(sdf(c_s(q_i)) - r_s)
                               + sum_{(a,b) self pairs} c(|c_a - c_b| - r_a - r_b) ]
              with c(d) the hinge-quadratic cost of ``chomp_kernel._cost`` (zero beyond eps),
              grad through the sphere Jacobian: d c_s / d q_j = w_j x (c_s - o_j) for the joints
              j above sphere s (w_j, o_j: joint j's world axis and origin from the kinematics)
  update      xi <- xi - (dt / eta) A^{-1} (grad F_o + lam grad F_s), at most ``max_step`` rad
              per waypoint, clipped to the joint limits

The obstacle term is the body-point sum of Zucker et al. Sec. 4 without its arc-length weight
and curvature term (joint space, not workspace). As a planner it starts from straight
joint-space interpolation and succeeds at the first iterate that passes the dense check
(``arm_collision``), checked every ``check_every`` iterations. Deterministic (rng unused).
"""
from __future__ import annotations

import math
import time

import numba as nb
import numpy as np

from ..constants import N_WAYPOINTS, SPACING
from ..geometry.arm_collision import arm_arrays, arm_clearance, sphere_centres
from ..geometry.compiled import scene_arrays, sdf_grad_point
from ..geometry.panda import N_JOINTS, panda
from ..geometry.scene import Scene
from .arm_expert import arm_endpoints
from .base import PlanResult
from .chomp import check_chomp_options, smoothness_metric_inverse
from .chomp_kernel import _cost

_JIT = dict(cache=True, fastmath=False)


@nb.njit(**_JIT)
def obstacle_cost_grad(q, eps, parent, static, kind, qindex, axis, held, frame, centre, radius, moving,
                       pairs, reach, sc, sr, bc, bh, br, ns, nbx, T, W, J, grad):
    """Sum of c over the moving spheres and the self pairs at q (7,); its gradient into grad (7,).
    T (F, 4, 4), W (S, 3), J (S, 7, 3) are scratch."""
    sphere_centres(q, parent, static, kind, qindex, axis, held, frame, centre, T, W)
    S = frame.shape[0]
    for s in range(S):                     # J[s, j] = w_j x (c_s - o_j) for joints above s, else 0
        for j in range(N_JOINTS):
            J[s, j, 0] = 0.0
            J[s, j, 1] = 0.0
            J[s, j, 2] = 0.0
        f = frame[s]
        while f >= 0:
            j = qindex[f]
            if j >= 0:
                wx = T[f, 0, 0] * axis[f, 0] + T[f, 0, 1] * axis[f, 1] + T[f, 0, 2] * axis[f, 2]
                wy = T[f, 1, 0] * axis[f, 0] + T[f, 1, 1] * axis[f, 1] + T[f, 1, 2] * axis[f, 2]
                wz = T[f, 2, 0] * axis[f, 0] + T[f, 2, 1] * axis[f, 1] + T[f, 2, 2] * axis[f, 2]
                rx, ry, rz = W[s, 0] - T[f, 0, 3], W[s, 1] - T[f, 1, 3], W[s, 2] - T[f, 2, 3]
                J[s, j, 0] = wy * rz - wz * ry
                J[s, j, 1] = wz * rx - wx * rz
                J[s, j, 2] = wx * ry - wy * rx
            f = parent[f]
    for j in range(N_JOINTS):
        grad[j] = 0.0
    g = np.empty(3)
    total = 0.0
    for s in range(S):
        if moving[s]:
            d = sdf_grad_point(W[s, 0], W[s, 1], W[s, 2], sc, sr, bc, bh, br, ns, nbx, g) - radius[s]
            c, dc = _cost(d, eps)
            total += c
            if dc != 0.0:
                for j in range(N_JOINTS):
                    grad[j] += dc * (g[0] * J[s, j, 0] + g[1] * J[s, j, 1] + g[2] * J[s, j, 2])
    for p in range(pairs.shape[0]):
        a, b = pairs[p, 0], pairs[p, 1]
        dx, dy, dz = W[a, 0] - W[b, 0], W[a, 1] - W[b, 1], W[a, 2] - W[b, 2]
        n = math.sqrt(dx * dx + dy * dy + dz * dz)
        c, dc = _cost(n - radius[a] - radius[b], eps)
        total += c
        if dc != 0.0 and n > 0.0:
            for j in range(N_JOINTS):
                grad[j] += dc * (dx * (J[a, j, 0] - J[b, j, 0]) + dy * (J[a, j, 1] - J[b, j, 1])
                                 + dz * (J[a, j, 2] - J[b, j, 2])) / n
    return total


@nb.njit(**_JIT)
def chomp_step(X, Ainv, eta, lam, eps, max_step, lower, upper, parent, static, kind, qindex, axis, held,
               frame, centre, radius, moving, pairs, reach, sc, sr, bc, bh, br, ns, nbx):
    """One covariant step on the interior of X (N, 7), in place."""
    N = X.shape[0]
    dt = 1.0 / (N - 1)
    T = np.empty((parent.shape[0], 4, 4))
    W = np.empty((frame.shape[0], 3))
    J = np.empty((frame.shape[0], N_JOINTS, 3))
    gq = np.empty(N_JOINTS)
    G = np.empty((N - 2, N_JOINTS))
    for i in range(1, N - 1):
        obstacle_cost_grad(X[i], eps, parent, static, kind, qindex, axis, held, frame, centre, radius, moving,
                           pairs, reach, sc, sr, bc, bh, br, ns, nbx, T, W, J, gq)
        for j in range(N_JOINTS):
            smooth = (2.0 * X[i, j] - X[i - 1, j] - X[i + 1, j]) / dt
            G[i - 1, j] = dt * gq[j] + lam * smooth
    D = (dt / eta) * (Ainv @ G)
    for i in range(N - 2):
        n = 0.0
        for j in range(N_JOINTS):
            n += D[i, j] * D[i, j]
        n = math.sqrt(n)
        k = max_step / n if n > max_step else 1.0
        for j in range(N_JOINTS):
            X[i + 1, j] = min(max(X[i + 1, j] - k * D[i, j], lower[j]), upper[j])


class ArmCHOMP:
    """CHOMP for the Panda from straight joint-space interpolation.

    iters 300, eta 0.1 (step regulariser), lam 0.05 (smoothness weight), eps 0.15 m (the cost is
    zero beyond this clearance), max_step 0.1 rad per waypoint and step, check_every 5. Chosen
    among four settings on the 23 problems of environments 250-252 where straight interpolation
    collides (it frees 7 of them; eta 1, max_step 0.05, eps 0.05 freed 4).
    """

    name = "chomp"

    def __init__(self, iters: int = 300, eta: float = 0.1, lam: float = 0.05, eps: float = 0.15,
                 max_step: float = 0.1, check_every: int = 5, spacing: float = SPACING):
        check_chomp_options({"iters": iters, "check_every": check_every}, 1, eta=eta, eps=eps,
                            max_step=max_step, spacing=spacing, lam=lam)
        self.iters, self.eta, self.lam, self.eps = int(iters), float(eta), float(lam), float(eps)
        self.max_step, self.check_every, self.spacing = float(max_step), int(check_every), float(spacing)

    def plan(self, scene: Scene, start, goal, rng: np.random.Generator | None = None) -> PlanResult:
        """start, goal (7,) -> PlanResult with the latest iterate (64, 7); success iff it is free."""
        t0 = time.perf_counter()
        m = panda()
        start, goal, ends, why = arm_endpoints(scene, start, goal)
        if why:
            return PlanResult(None, False, why, time.perf_counter() - t0)
        X = start + np.linspace(0, 1, N_WAYPOINTS)[:, None] * (goal - start)
        arrs = scene_arrays(scene)
        full = arm_arrays() + arrs + (int(arrs[1].shape[0]), int(arrs[3].shape[0]))
        Ainv = smoothness_metric_inverse(N_WAYPOINTS - 2)
        clr = float(arm_clearance(X, scene, self.spacing))
        it = 0
        while clr < 0 and it < self.iters:
            for _ in range(self.check_every):
                chomp_step(X, Ainv, self.eta, self.lam, self.eps, self.max_step, m.lower, m.upper, *full)
            it += self.check_every
            clr = float(arm_clearance(X, scene, self.spacing))
        ok = clr >= 0
        return PlanResult(X, ok, "" if ok else f"still colliding after {it} iterations",
                          time.perf_counter() - t0, {"iters": it, "clearance": clr})

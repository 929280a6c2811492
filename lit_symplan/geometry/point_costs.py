"""Obstacle costs at a robot's body points, batched and compiled (numba): the one kernel behind
cost guidance (``objectives.guidance``) and CHOMP in a state space's own coordinates
(``planners.chomp_space``).

For points p (each with its sphere radius r) of row b, d = sdf(p) - r the sphere's signed
clearance, and

    hinge       c(d) = max(0, m - d)                      (guidance; m the margin)
    chomp       c(d) = -d + eps/2 (d < 0),  (d - eps)^2 / (2 eps) (0 <= d <= eps),  0 beyond

the kernel returns sum c over the row's points and dc/dp = c'(d) grad sdf(p) at each point,
grad sdf the gradient of the nearest primitive (``compiled.sdf_grad_point``, the subgradient
autograd picks through the min as well). A state space carries these point gradients to its own
tangent (``StateSpace.pull_back``).
"""
from __future__ import annotations

import numba as nb
import numpy as np

from .compiled import sdf_grad_point

_JIT = dict(cache=True, fastmath=False)

HINGE, CHOMP_COST = 0, 1


@nb.njit(**_JIT)
def chomp_cost(d, eps):
    """CHOMP's c(d) and dc/dd (module docstring)."""
    if d < 0.0:
        return -d + 0.5 * eps, -1.0
    if d < eps:
        return (d - eps) * (d - eps) / (2.0 * eps), (d - eps) / eps
    return 0.0, 0.0


@nb.njit(**_JIT)
def point_cost(s, r, kind, param):
    """c and dc/dd at a point of sdf s and radius r (d = s - r), for ``kind`` (module docstring)."""
    if kind == HINGE:
        if s < r + param:                  # the threshold form: bit-equal to sdf < rho + margin
            return r + param - s, -1.0
        return 0.0, 0.0
    return chomp_cost(s - r, param)


@nb.njit(**_JIT)
def point_cost_rows(P, radius, sc, sr, bc, bh, br, ns, nbx, kind, param):
    """P (B, M, K, 3) points, radius (K,) of point k, batched scene arrays (rows B) -> cost (B, M)
    summed over k and its gradient (B, M, K, 3). kind HINGE (param: the margin) or CHOMP_COST
    (param: eps)."""
    B, M, K = P.shape[0], P.shape[1], P.shape[2]
    cost = np.zeros((B, M))
    grad = np.zeros((B, M, K, 3))
    g = np.empty(3)
    for b in range(B):
        for m in range(M):
            for k in range(K):
                s = sdf_grad_point(P[b, m, k, 0], P[b, m, k, 1], P[b, m, k, 2], sc[b], sr[b], bc[b], bh[b],
                                   br[b], ns[b], nbx[b], g)
                c, dc = point_cost(s, radius[k], kind, param)
                if dc != 0.0:
                    cost[b, m] += c
                    grad[b, m, k, 0] = dc * g[0]
                    grad[b, m, k, 1] = dc * g[1]
                    grad[b, m, k, 2] = dc * g[2]
    return cost, grad

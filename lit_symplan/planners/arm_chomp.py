"""CHOMP (Zucker et al. 2013) in the Panda's joint space: ``SpaceCHOMP`` (``planners.chomp_space``,
the one CHOMP of every state space's own coordinates) on ``ArmJoints`` with the arm's planner
setting.

Waypoints q_0..q_{N-1} (N, 7), the N-2 interior ones xi, dt = 1 / (N - 1):

  smoothness  F_s = 1/(2 dt) sum_i |q_{i+1} - q_i|^2,   grad = (A xi + b) / dt,  A = tridiag(-1, 2, -1)
  obstacle    F_o = dt sum_i [ sum_{s moving} c(sdf(c_s(q_i)) - r_s)
                               + sum_{(a,b) self pairs} c(|c_a - c_b| - r_a - r_b) ]
              with c(d) CHOMP's hinge-quadratic cost (``geometry.point_costs``, zero beyond eps),
              grad through the sphere Jacobian: d c_s / d q_j = w_j x (c_s - o_j) for the joints
              j above sphere s (``geometry.arm_jacobian``)
  update      xi <- xi - (dt / eta) A^{-1} (grad F_o + lam grad F_s), at most ``max_step`` rad
              per waypoint, clipped to the joint limits

The obstacle term is the body-point sum of Zucker et al. Sec. 4 without its arc-length weight
and curvature term (joint space, not workspace). As a planner it starts from straight
joint-space interpolation and succeeds at the first iterate that passes the dense check
(``arm_collision``), checked every ``check_every`` iterations. Deterministic (rng unused).
"""
from __future__ import annotations

from ..constants import SPACING
from ..geometry.spaces import ArmJoints
from .chomp_space import SpaceCHOMP


class ArmCHOMP(SpaceCHOMP):
    """CHOMP for the Panda from straight joint-space interpolation.

    iters 300, eta 0.1 (step regulariser), lam 0.05 (smoothness weight), eps 0.15 m (the cost is
    zero beyond this clearance), max_step 0.1 rad per waypoint and step, check_every 5. Chosen
    among four settings on the 23 problems of environments 250-252 where straight interpolation
    collides (it frees 7 of them; eta 1, max_step 0.05, eps 0.05 freed 4).
    """

    def __init__(self, iters: int = 300, eta: float = 0.1, lam: float = 0.05, eps: float = 0.15,
                 max_step: float = 0.1, check_every: int = 5, spacing: float = SPACING):
        if int(check_every) != check_every or check_every < 1:
            raise ValueError(f"check_every must be a positive integer, got {check_every}")
        super().__init__(ArmJoints(), iters=iters, eta=eta, lam=lam, eps=eps, max_step=max_step,
                         check_every=check_every, spacing=spacing)

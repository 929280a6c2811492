"""The L-shaped rigid body of the paper's second state space (Sec. 5, "Replications").

Five spheres of radius rho = 0.03 rigidly attached to a pose (p, R) in SE(3). In the body
frame the sphere centres lie in the x-y plane on an L: a corner, a long arm of three more
spheres evenly spaced along +x (length ``LONG_ARM``) and a short arm of one sphere along +y
(length ``SHORT_ARM``), then shifted so the reference point p is the centroid of the centres:

    corner-based:  (0,0,0) (a/3,0,0) (2a/3,0,0) (a,0,0) | (0,b,0)     a = LONG_ARM, b = SHORT_ARM
    body offsets o_j = those minus their mean (0.4 a, 0.2 b, 0)

Centres in the world: c_j(p, R) = p + R o_j. The arms have different lengths, so no rotation
other than the identity maps the set {o_j} to itself: the body has trivial symmetry and the
orientation is fully observable (the domain is not secretly easier than SE(3)).

How the arm lengths were chosen (calibrated as the obstacles were, to the paper's floor): the
paper gives no dimensions, only that geodesic interpolation is collision-free on 4.8% of its
held-out rigid problems. With the arms at 3:1 (a = 0.15 s, b = 0.05 s, spacing 0.05 s) the scale
s was swept and, for each s, the 500 rigid held-out problems (envs 250..299 x 10 pairs; both ends
must be free for *that* body, so the problems change with it) were drawn and their geodesics
checked densely (``benchmarks/rigid_body_floor.py``):

    s            1.0   1.5   1.6   1.7   1.75  1.8   1.85  1.875 1.9   1.925 1.95  2.0   2.2
    floor (%)    9.8   6.6   6.4   5.4   5.6   5.4   5.2   5.2   5.0   4.6   4.4   4.4   4.4

s = 1.9 (floor 5.0%, inside 4.8 +- 0.5) gives a = 0.285, b = 0.095, sphere spacing 0.095 (a gap
of 0.035 between neighbouring spheres, far below the smallest obstacle: sphere radius 0.16,
box half extent 0.10).
Extent: 0.345 along the long arm, 0.155 along the short one (including the radius);
r_max = max_j |o_j| ~ 0.172. The body before this calibration was s = 1 (floor 9.8%).
"""
from __future__ import annotations

import numpy as np
import torch

from ..constants import ROBOT_RADIUS

#: arm lengths of the calibrated L (module docstring: the floor sweep that chose them)
LONG_ARM = 0.285
SHORT_ARM = 0.095


def l_body_offsets(long_arm: float = LONG_ARM, short_arm: float = SHORT_ARM) -> np.ndarray:
    """(5, 3) body-frame sphere centres of the L with these arm lengths, centred on their mean."""
    if not (long_arm > 0 and short_arm > 0) or long_arm == short_arm:
        raise ValueError(f"arm lengths must be positive and different (else the L is symmetric), "
                         f"got long_arm={long_arm}, short_arm={short_arm}")
    corner = np.array([[0.0, 0.0, 0.0], [long_arm / 3, 0.0, 0.0], [2 * long_arm / 3, 0.0, 0.0],
                       [long_arm, 0.0, 0.0], [0.0, short_arm, 0.0]])
    return corner - corner.mean(0)


L_BODY_OFFSETS = l_body_offsets()                     # (5, 3) body-frame sphere centres
L_BODY_RADIUS = ROBOT_RADIUS
L_BODY_MAX_OFFSET = float(np.linalg.norm(L_BODY_OFFSETS, axis=1).max())   # r_max ~ 0.172


def sphere_centers(positions, rotations, offsets=L_BODY_OFFSETS):
    """c_j = p + R o_j.  positions (..., 3), rotations (..., 3, 3) -> (..., K, 3).

    torch or numpy, following ``positions``; ``offsets`` (K, 3) in the body frame.
    """
    if isinstance(positions, torch.Tensor):
        o = torch.as_tensor(offsets, dtype=positions.dtype, device=positions.device)
        return positions[..., None, :] + torch.einsum("...ij,kj->...ki", rotations, o)
    p = np.asarray(positions, dtype=np.float64)
    return p[..., None, :] + np.einsum("...ij,kj->...ki", np.asarray(rotations, np.float64), offsets)

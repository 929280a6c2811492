"""The L-shaped rigid body of the paper's second state space (Sec. 5, "Replications").

Five spheres of radius rho = 0.03 rigidly attached to a pose (p, R) in SE(3). In the body
frame the sphere centres lie in the x-y plane on an L: a corner, a long arm of three more
spheres along +x (length 0.15) and a short arm of one sphere along +y (length 0.05), spacing
0.05, then shifted so the reference point p is the centroid of the five centres:

    corner-based:  (0,0,0) (.05,0,0) (.10,0,0) (.15,0,0) | (0,.05,0)
    body offsets o_j = those minus their mean (0.06, 0.01, 0):
        (-.06,-.01,0) (-.01,-.01,0) (.04,-.01,0) (.09,-.01,0) (-.06,.04,0)

Centres in the world: c_j(p, R) = p + R o_j. The arms have different lengths, so no rotation
other than the identity maps the set {o_j} to itself: the body has trivial symmetry and the
orientation is fully observable (the domain is not secretly easier than SE(3)).
Extent: 0.21 along the long arm, 0.11 along the short one (including the radius).
"""
from __future__ import annotations

import numpy as np
import torch

from ..constants import ROBOT_RADIUS

_CORNER = np.array([[0.00, 0.00, 0.0], [0.05, 0.00, 0.0], [0.10, 0.00, 0.0], [0.15, 0.00, 0.0],
                    [0.00, 0.05, 0.0]])
L_BODY_OFFSETS = _CORNER - _CORNER.mean(0)            # (5, 3) body-frame sphere centres
L_BODY_RADIUS = ROBOT_RADIUS
L_BODY_MAX_OFFSET = float(np.linalg.norm(L_BODY_OFFSETS, axis=1).max())   # r_max ~ 0.0906


def sphere_centers(positions, rotations, offsets=L_BODY_OFFSETS):
    """c_j = p + R o_j.  positions (..., 3), rotations (..., 3, 3) -> (..., K, 3).

    torch or numpy, following ``positions``; ``offsets`` (K, 3) in the body frame.
    """
    if isinstance(positions, torch.Tensor):
        o = torch.as_tensor(offsets, dtype=positions.dtype, device=positions.device)
        return positions[..., None, :] + torch.einsum("...ij,kj->...ki", rotations, o)
    p = np.asarray(positions, dtype=np.float64)
    return p[..., None, :] + np.einsum("...ij,kj->...ki", np.asarray(rotations, np.float64), offsets)

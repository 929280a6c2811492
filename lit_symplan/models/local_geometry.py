"""Local geometry features (paper Sec. 5.3): each waypoint gets d_O and grad d_O there.

Computed on the frame scene at the frame waypoints, so it works in every frame: the signed
distance is frame-invariant and the gradient, a free vector, comes out already rotated into
the frame. For the SO(2) backbone (d, grad_axial) are invariant and grad_(y,z) rotates.

"There" is where the state space says the robot is (``StateSpace.geometry_points``): the
point mass's position (4 numbers per waypoint), or each of the rigid body's K = 5 sphere
centres (4 K = 20 numbers: [d_1, grad d_1, ..., d_5, grad d_5]).
"""
from __future__ import annotations

import torch

from ..geometry.scene import Scene
from ..geometry.sdf import sdf_and_grad_values
from ..geometry.spaces import Euclidean3, StateSpace

#: distances are clipped here: beyond it, nothing is near (the workspace is [-1, 1]^3)
SDF_CLIP = 1.0
#: numbers per point at which the geometry is read: [d, grad d]
LOCAL_GEOMETRY_DIM = 4
R3 = Euclidean3()


def local_geometry_dim(space: StateSpace = R3) -> int:
    """Numbers per waypoint that ``local_geometry_features`` gives on ``space`` (4 K)."""
    return LOCAL_GEOMETRY_DIM * space.geometry_point_count


def local_geometry_features(x_f: torch.Tensor, scene_f: Scene, space: StateSpace = R3) -> torch.Tensor:
    """x_f (B, N, feature_dim) frame waypoints, scene_f batched over B -> (B, N, 4 K) =
    [d, grad d] at each of the K geometry points of every waypoint (K = 1: the point mass)."""
    from ..frames.base import full_precision
    with torch.no_grad(), full_precision(x_f):     # input features, exact, not trained through
        pts = space.geometry_points(x_f)           # (B, N, K, 3)
        d, g = sdf_and_grad_values(pts, scene_f)   # (B, N, K), (B, N, K, 3); numba on the CPU
    d = d.clamp(-SDF_CLIP, SDF_CLIP)               # also maps an empty scene's +inf to the clip
    return torch.cat([d[..., None], g], -1).flatten(-2)

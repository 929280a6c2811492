"""Local geometry features (paper Sec. 5.3): each waypoint gets d_O and grad d_O there.

Computed on the frame scene at the frame waypoints, so it works in every frame: the signed
distance is frame-invariant and the gradient, a free vector, comes out already rotated into
the frame. For the SO(2) backbone (d, grad_axial) are invariant and grad_(y,z) rotates.
"""
from __future__ import annotations

import torch

from ..geometry.scene import Scene
from ..geometry.sdf import sdf_and_grad_values

#: distances are clipped here: beyond it, nothing is near (the workspace is [-1, 1]^3)
SDF_CLIP = 1.0
LOCAL_GEOMETRY_DIM = 4


def local_geometry_features(x_f: torch.Tensor, scene_f: Scene) -> torch.Tensor:
    """x_f (B, N, 3) frame waypoints, scene_f batched over B -> (B, N, 4) = [d, grad d]."""
    from ..frames.base import full_precision
    with torch.no_grad(), full_precision(x_f):     # input features, exact, not trained through
        d, g = sdf_and_grad_values(x_f, scene_f)   # (B, N), (B, N, 3); numba on the CPU
    d = d.clamp(-SDF_CLIP, SDF_CLIP)               # also maps an empty scene's +inf to the clip
    return torch.cat([d[..., None], g], -1)

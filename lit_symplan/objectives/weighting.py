"""Per-waypoint loss weights: more weight where the expert path passes close to an obstacle.

    w_i = 1 + alpha * exp(-max(d(x1_i), 0) / sigma)

with d the signed distance of the expert waypoint x1_i to the scene. A probe, not the paper's
loss (alpha = 0 is the paper's uniform weighting). The hypothesis it tests: the fitted model's
failures are small errors at obstacle edges (docs/experiments/one_environment.md section 3.1:
most colliding samples miss by a few hundredths), while the loss spends most of its weight on
waypoints in open space, where an error of the same size costs nothing. Defined for the point
mass (positions in R^3) only.
"""
from __future__ import annotations

import torch

from ..geometry.scene import Scene
from ..geometry.sdf import sdf_and_grad_values


def check_clearance_weighting(weight: float, scale: float) -> tuple[float, float]:
    if not weight >= 0:
        raise ValueError(f"clearance_weight must be >= 0, got {weight}")
    if not scale > 0:
        raise ValueError(f"clearance_scale must be > 0, got {scale}")
    return float(weight), float(scale)


def clearance_weights(paths: torch.Tensor, scene: Scene, weight: float, scale: float) -> torch.Tensor:
    """paths (B, N, 3) world waypoints, scene batched over B -> weights (B, N, 1), >= 1."""
    if paths.shape[-1] != 3:
        raise ValueError(f"clearance weighting is defined for point-mass paths (B, N, 3), got "
                         f"{tuple(paths.shape)}")
    with torch.no_grad():
        d, _ = sdf_and_grad_values(paths, scene)                   # +inf in a scene with no obstacle
    return 1.0 + weight * torch.exp(-d.clamp(min=0.0) / scale)[..., None]

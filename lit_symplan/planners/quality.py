"""Per-path quality numbers shared by the hybrid planner and the planner comparison.

    length      polyline length of the 64 waypoints (metres; radians for joint paths)
    roughness   mean |x_{i+1} - 2 x_i + x_{i-1}| over interior waypoints and coordinates
                (the "roughness" of eval/shape.py for one path; lower is smoother)
    clearance   the dense check's min over the resampled polyline of sdf - rho
                (``SceneArrays.clearance``; >= 0 iff the path is free)
"""
from __future__ import annotations

import numpy as np


def _paths(paths) -> np.ndarray:
    x = np.asarray(paths, np.float64)
    if x.ndim < 2 or x.shape[-1] < 1 or x.shape[-2] < 3:
        raise ValueError(f"paths must have shape (..., N>=3, c), got {x.shape}")
    return x


def path_length(paths) -> np.ndarray:
    """(..., N, c) -> (...) polyline length."""
    x = _paths(paths)
    return np.linalg.norm(np.diff(x, axis=-2), axis=-1).sum(-1)


def path_roughness(paths) -> np.ndarray:
    """(..., N, c) -> (...) mean absolute second difference (lower is smoother)."""
    x = _paths(paths)
    return np.abs(x[..., 2:, :] - 2 * x[..., 1:-1, :] + x[..., :-2, :]).mean(axis=(-1, -2))

"""Shape statistics of sampled paths: how they fail, beside the free rate.

    roughness   mean |x_{i+1} - 2 x_i + x_{i-1}| over interior waypoints and coordinates
    length      polyline length / |g - s| (on ``StateSpace.path_coordinates``)
    clearance   mean over samples of the minimum clearance (the results file's own)

The expert's paths read roughness 0.0014 and length 1.28 on held-out problems; a sampler that
hugs the line through obstacles reads length near 1 and negative clearance, and one that leaves
white prior noise in its samples reads high roughness.
"""
from __future__ import annotations

import numpy as np

from ..planners.quality import path_length, path_roughness


def shape_stats(samples: np.ndarray, start: np.ndarray, goal: np.ndarray, clearance: np.ndarray) -> dict:
    """samples (Q, K, N, c), start/goal (Q, c), clearance (Q, K) -> the three numbers above."""
    x = np.asarray(samples, np.float64)
    if x.ndim != 4 or np.shape(start)[-1] != x.shape[-1]:
        raise ValueError(f"samples must be (Q, K, N, c) with start (Q, c), got {x.shape}, {np.shape(start)}")
    length = path_length(x)
    chord = np.linalg.norm(np.asarray(goal) - np.asarray(start), axis=-1)[:, None]
    return {"roughness": float(path_roughness(x).mean()), "length_ratio": float((length / chord).mean()),
            "clearance": float(np.asarray(clearance, np.float64).mean())}


def results_shape(d) -> dict:
    """shape_stats of a results mapping (results.py schema), on the space's path coordinates
    (``StateSpace.path_coordinates``: the positions, a pose's reference point; the arm's joint
    angles): the same three numbers for every state space."""
    from .results import path_coordinates
    x = (path_coordinates(d[k], d) for k in ("samples", "start", "goal"))
    return shape_stats(*x, d["clearance"])

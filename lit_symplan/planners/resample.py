"""Arc-length resampling of a polyline (in R^d) to a fixed number of waypoints.

``resample_uniform`` places n points at equal arc length s_j = j L / (n - 1) along the polyline
(endpoints exact). It cuts corners by at most half a waypoint spacing, so it can turn a valid
polyline into a colliding one near tight corners; ``keep_vertices=True`` instead keeps every
vertex and spreads the remaining points over the segments in proportion to their length, so the
output traces exactly the same polyline (same collision status) at near-uniform spacing.
"""
from __future__ import annotations

import numpy as np

from ..constants import N_WAYPOINTS


def _clean(path) -> np.ndarray:
    P = np.asarray(path, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] < 1 or P.shape[0] < 2:
        raise ValueError(f"path must have shape (K>=2, d), got {P.shape}")
    if not np.all(np.isfinite(P)):
        raise ValueError("path has non-finite coordinates")
    keep = np.ones(len(P), bool)
    keep[1:] = np.linalg.norm(np.diff(P, axis=0), axis=1) > 0       # drop repeated vertices
    return P[keep]


def resample_uniform(path, n: int = N_WAYPOINTS, keep_vertices: bool = False) -> np.ndarray:
    """Polyline (K, d) -> (n, d) at uniform Euclidean arc length (d = 3: points; d = 7: the
    Panda's joint space, where a polyline is what the arm's dense check traces); out[0] ==
    path[0], out[-1] == path[-1].

    A path of zero length (start == goal) returns n copies of the point.
    """
    if n < 2:
        raise ValueError(f"n must be >= 2, got {n}")
    P = _clean(path)
    first, last = np.asarray(path, np.float64)[0], np.asarray(path, np.float64)[-1]
    if len(P) == 1:
        return np.repeat(first[None], n, 0)
    seg = np.linalg.norm(np.diff(P, axis=0), axis=1)                # (K-1,)
    if keep_vertices:
        out = _keep_vertices(P, seg, n)
    else:
        s = np.concatenate([[0.0], np.cumsum(seg)])                 # (K,)
        t = np.linspace(0.0, s[-1], n)
        out = np.stack([np.interp(t, s, P[:, k]) for k in range(P.shape[1])], 1)
    out[0] = first
    out[-1] = last
    return out


def _keep_vertices(P: np.ndarray, seg: np.ndarray, n: int) -> np.ndarray:
    K = len(P)
    if K > n:
        raise ValueError(f"keep_vertices needs at most n={n} vertices, the path has {K}")
    extra = n - K                                                   # interior points to place
    share = extra * seg / seg.sum()
    m = np.floor(share).astype(int)
    rem = extra - m.sum()
    if rem:                                                         # largest remainders first
        m[np.argsort(-(share - m), kind="stable")[:rem]] += 1
    parts = [P[:1]]
    for i in range(K - 1):
        t = np.arange(1, m[i] + 2) / (m[i] + 1)
        parts.append(P[i] + t[:, None] * (P[i + 1] - P[i]))
    out = np.concatenate(parts, 0)
    assert out.shape == (n, P.shape[1])
    return out

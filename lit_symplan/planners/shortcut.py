"""Random shortcutting of a collision-free polyline (Geraerts & Overmars style, "partial").

Each iteration draws two arc-length positions a < b uniformly on the current polyline; if the
straight segment between the points there is free for the robot sphere (conservative
advancement, ``segment_free``), the part of the path between them is replaced by that segment.
The path stays collision-free throughout (each accepted segment is checked), never gets longer
(a chord is no longer than the arc it replaces) and keeps its endpoints. All randomness comes
from the numpy Generator, so the result is a pure function of (path, scene, rng state).
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..constants import ROBOT_RADIUS
from ..geometry.compiled import segment_free
from .common import PLAN_MARGIN, as_arrays

DEFAULT_ITERS = 64
MIN_STEP = 1e-3           # conservative-advancement floor (the check's resolution near contact)


@nb.njit(cache=True)
def _shortcut_kernel(P0, u, rho, sc, sr, bc, bh, br, ns, nbx, min_step):
    cap = P0.shape[0] + 2 * u.shape[0] + 2
    P = np.empty((cap, 3))
    Q = np.empty((cap, 3))
    K = P0.shape[0]
    P[:K] = P0
    s = np.empty(cap)
    for it in range(u.shape[0]):
        s[0] = 0.0
        for i in range(K - 1):
            dx, dy, dz = P[i + 1, 0] - P[i, 0], P[i + 1, 1] - P[i, 1], P[i + 1, 2] - P[i, 2]
            s[i + 1] = s[i] + math.sqrt(dx * dx + dy * dy + dz * dz)
        L = s[K - 1]
        a, b = u[it, 0] * L, u[it, 1] * L
        if a > b:
            a, b = b, a
        ia = 0
        while ia < K - 2 and s[ia + 1] <= a:
            ia += 1
        ib = ia
        while ib < K - 2 and s[ib + 1] < b:
            ib += 1
        if ia == ib:                       # both on one segment: already straight there
            continue
        ta = (a - s[ia]) / max(s[ia + 1] - s[ia], 1e-300)
        tb = (b - s[ib]) / max(s[ib + 1] - s[ib], 1e-300)
        pa = P[ia] + ta * (P[ia + 1] - P[ia])
        pb = P[ib] + tb * (P[ib + 1] - P[ib])
        if not segment_free(pa[0], pa[1], pa[2], pb[0], pb[1], pb[2], rho,
                            sc, sr, bc, bh, br, ns, nbx, min_step):
            continue
        # new path: P[0..ia], pa, pb, P[ib+1..K-1]
        k = 0
        for i in range(ia + 1):
            Q[k] = P[i]
            k += 1
        Q[k] = pa
        k += 1
        Q[k] = pb
        k += 1
        for i in range(ib + 1, K):
            Q[k] = P[i]
            k += 1
        # drop vertices closer than 1e-9 to their predecessor (the split points may coincide)
        K = 1
        P[0] = Q[0]
        for i in range(1, k):
            d = abs(Q[i, 0] - P[K - 1, 0]) + abs(Q[i, 1] - P[K - 1, 1]) + abs(Q[i, 2] - P[K - 1, 2])
            if d > 1e-9 or i == k - 1:
                P[K] = Q[i]
                K += 1
        P[K - 1] = Q[k - 1]
    return P[:K].copy()


def shortcut(path, scene, rng: np.random.Generator, iters: int = DEFAULT_ITERS,
             rho: float = ROBOT_RADIUS + PLAN_MARGIN, min_step: float = MIN_STEP) -> np.ndarray:
    """Random shortcutting: collision-free polyline (K, 3) -> shorter polyline (K', 3).

    path[0] and path[-1] are kept exactly. ``scene`` is a Scene (or the planners' SceneArrays).
    Consumes exactly 2 * iters uniforms from ``rng``.
    """
    P = np.ascontiguousarray(path, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != 3 or P.shape[0] < 2:
        raise ValueError(f"path must have shape (K>=2, 3), got {P.shape}")
    if iters < 0:
        raise ValueError(f"iters must be >= 0, got {iters}")
    arr = as_arrays(scene)
    u = rng.random((int(iters), 2))
    out = _shortcut_kernel(P, u, float(rho), *arr.full, float(min_step))
    out[0] = P[0]
    out[-1] = P[-1]
    return out

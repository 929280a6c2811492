"""Per-primitive signed distances and their gradients (TrajOpt linearises each obstacle
separately, as in Schulman et al. 2014, rather than the min over obstacles, whose gradient jumps).

The per-primitive kernels of ``geometry/compiled.py`` (tested against ``sdf``: the row-wise min
of D equals the scene sdf).
"""
from __future__ import annotations

import numba as nb
import numpy as np

from ..geometry.compiled import box_distance, box_gradient, sphere_distance, sphere_gradient


@nb.njit(cache=True)
def primitive_distances(P, sc, sr, bc, bh, br, ns, nbx):
    """P (M, 3) -> D (M, ns + nbx) signed distances, G (M, ns + nbx, 3) their gradients."""
    M = P.shape[0]
    D = np.empty((M, ns + nbx))
    G = np.empty((M, ns + nbx, 3))
    for k in range(M):
        x, y, z = P[k, 0], P[k, 1], P[k, 2]
        for i in range(ns):
            D[k, i] = sphere_distance(x, y, z, sc, sr, i)
            sphere_gradient(x, y, z, sc, i, G[k, i])
        for i in range(nbx):
            D[k, ns + i] = box_distance(x, y, z, bc, bh, br, i)
            box_gradient(x, y, z, bc, bh, br, i, G[k, ns + i])
    return D, G

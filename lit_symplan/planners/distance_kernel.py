"""Per-primitive signed distances and their gradients (TrajOpt linearises each obstacle
separately, as in Schulman et al. 2014, rather than the min over obstacles, whose gradient jumps).

Same box/sphere formulas as ``geometry/compiled.py`` (tested against ``sdf``: the row-wise min
of D equals the scene sdf).
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np


@nb.njit(cache=True)
def primitive_distances(P, sc, sr, bc, bh, br, ns, nbx):
    """P (M, 3) -> D (M, ns + nbx) signed distances, G (M, ns + nbx, 3) their gradients."""
    M = P.shape[0]
    D = np.empty((M, ns + nbx))
    G = np.empty((M, ns + nbx, 3))
    for k in range(M):
        x = P[k, 0]; y = P[k, 1]; z = P[k, 2]
        for i in range(ns):
            dx = x - sc[i, 0]; dy = y - sc[i, 1]; dz = z - sc[i, 2]
            n = math.sqrt(dx * dx + dy * dy + dz * dz)
            D[k, i] = n - sr[i]
            if n > 0:
                G[k, i, 0] = dx / n; G[k, i, 1] = dy / n; G[k, i, 2] = dz / n
            else:
                G[k, i, 0] = 1.0; G[k, i, 1] = 0.0; G[k, i, 2] = 0.0
        for i in range(nbx):
            j = ns + i
            dx = x - bc[i, 0]; dy = y - bc[i, 1]; dz = z - bc[i, 2]
            l0 = br[i, 0, 0] * dx + br[i, 1, 0] * dy + br[i, 2, 0] * dz
            l1 = br[i, 0, 1] * dx + br[i, 1, 1] * dy + br[i, 2, 1] * dz
            l2 = br[i, 0, 2] * dx + br[i, 1, 2] * dy + br[i, 2, 2] * dz
            qx = abs(l0) - bh[i, 0]; qy = abs(l1) - bh[i, 1]; qz = abs(l2) - bh[i, 2]
            ox = max(qx, 0.0); oy = max(qy, 0.0); oz = max(qz, 0.0)
            no = math.sqrt(ox * ox + oy * oy + oz * oz)
            D[k, j] = no + min(max(qx, max(qy, qz)), 0.0)
            if no > 0:
                g0 = ox / no; g1 = oy / no; g2 = oz / no
            else:
                g0 = 0.0; g1 = 0.0; g2 = 0.0
                if qx >= qy and qx >= qz:
                    g0 = 1.0
                elif qy >= qz:
                    g1 = 1.0
                else:
                    g2 = 1.0
            g0 = g0 if l0 >= 0 else -g0
            g1 = g1 if l1 >= 0 else -g1
            g2 = g2 if l2 >= 0 else -g2
            for r in range(3):
                G[k, j, r] = br[i, r, 0] * g0 + br[i, r, 1] * g1 + br[i, r, 2] * g2
    return D, G

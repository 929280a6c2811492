"""The collision hinge's gradient in closed form, compiled (numba): the fast path of
``CollisionGuidance`` (the torch autograd path of ``CostGuidance`` gives the same numbers,
tests/objectives/test_guidance.py, at several times the cost on a CPU).

For points p of row b and threshold c = rho + margin,

    d/dp max(0, c - sdf(p)) = -grad sdf(p)  where sdf(p) < c,  else 0,

with grad sdf the gradient of the nearest primitive (``geometry.compiled.sdf_grad_point``, the
subgradient autograd picks through the min as well).
"""
from __future__ import annotations

import numba as nb
import numpy as np

from ..geometry.compiled import sdf_grad_point


@nb.njit(cache=True, fastmath=False)
def hinge_gradient_rows(P, sc, sr, bc, bh, br, ns, nbx, threshold):
    """P (B, M, 3), batched scene arrays (padded, counts ns/nbx (B,)) -> (B, M, 3) hinge gradient."""
    B, M = P.shape[0], P.shape[1]
    out = np.zeros((B, M, 3))
    g = np.empty(3)
    for b in range(B):
        for k in range(M):
            d = sdf_grad_point(P[b, k, 0], P[b, k, 1], P[b, k, 2], sc[b], sr[b], bc[b], bh[b], br[b],
                               ns[b], nbx[b], g)
            if d < threshold:
                out[b, k, 0] = -g[0]
                out[b, k, 1] = -g[1]
                out[b, k, 2] = -g[2]
    return out

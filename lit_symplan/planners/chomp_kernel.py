"""The compiled CHOMP iteration (Zucker et al. 2013, Sec. 3-4), one numba call per run.

Waypoints x_0..x_{N-1} at times t_i = i dt, dt = 1/(N-1); the N-2 interior ones form xi.

  smoothness  F_s = 1/(2 dt) sum_i |x_{i+1} - x_i|^2,   grad = (A xi + b) / dt,
              A = tridiag(-1, 2, -1) (finite differences), the metric of the covariant step
  obstacle    F_o = sum_i c(x_i) |x'_i| dt   (arc-length weighted, so speed does not pay)
              c(d) = -d + eps/2 (d < 0),  (d - eps)^2 / (2 eps) (0 <= d <= eps),  0 beyond,
              d = sdf(x) - rho: the robot sphere's signed clearance
  functional gradient at x_i (Zucker eq. 15):
              g_i = |x'| dt [ (I - x^ x^T) grad c - c kappa ],  kappa = (I - x^ x^T) x'' / |x'|^2
  update      xi <- xi - (dt / eta) A^{-1} (g_o + lam g_s)     (lam / eta: share of the
              smoothness residual removed per step)

Speed, exact: every ``cull_every`` iterations the obstacles are culled to those within
eps + rho + (cull_every + 1) max_step of some waypoint or midpoint. A waypoint moves at most
max_step a step, so until the next cull no dropped obstacle can come within eps + rho of the
path, where it would change the cost or its gradient; the iterates are identical to the unculled
ones (tested), at a fraction of the distance evaluations.

Extension, documented: the obstacle term is also evaluated at every segment midpoint, its
projected gradient split equally onto the two neighbours (no curvature term there), so the gaps
between waypoints, which the dense check sees, are pushed out too. The step is scaled down to at
most max_step per waypoint, and waypoints are clipped to the workspace cube.
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..geometry.compiled import _path_min_sdf, sdf_grad_point, sdf_point
from ..geometry.point_costs import chomp_cost as _cost

_JIT = dict(cache=True, fastmath=False)


@nb.njit(**_JIT)
def chomp_objective_kernel(X, lam, eps, rho, sc, sr, bc, bh, br, ns, nbx):
    """U = F_o (waypoints + midpoints, arc-length weighted) + lam F_s for a path X (N, 3)."""
    N = X.shape[0]
    dt = 1.0 / (N - 1)
    g = np.empty(3)
    fs = 0.0
    fo = 0.0
    for i in range(N - 1):
        ex, ey, ez = X[i + 1, 0] - X[i, 0], X[i + 1, 1] - X[i, 1], X[i + 1, 2] - X[i, 2]
        sl = ex * ex + ey * ey + ez * ez
        fs += 0.5 * sl / dt
        mx = 0.5 * (X[i, 0] + X[i + 1, 0])
        my = 0.5 * (X[i, 1] + X[i + 1, 1])
        mz = 0.5 * (X[i, 2] + X[i + 1, 2])
        c, _ = _cost(sdf_grad_point(mx, my, mz, sc, sr, bc, bh, br, ns, nbx, g) - rho, eps)
        fo += c * math.sqrt(sl)
    for i in range(1, N - 1):
        vx = 0.5 * (X[i + 1, 0] - X[i - 1, 0])
        vy = 0.5 * (X[i + 1, 1] - X[i - 1, 1])
        vz = 0.5 * (X[i + 1, 2] - X[i - 1, 2])
        c, _ = _cost(sdf_grad_point(X[i, 0], X[i, 1], X[i, 2], sc, sr, bc, bh, br, ns, nbx, g) - rho, eps)
        fo += c * math.sqrt(vx * vx + vy * vy + vz * vz)
    return fo + lam * fs


@nb.njit(**_JIT)
def _cull(X, R, sc, sr, bc, bh, br, ns, nbx):
    """Obstacles within R of some waypoint or segment midpoint of X -> compacted arrays."""
    keep_s = np.zeros(ns, np.bool_)
    keep_b = np.zeros(nbx, np.bool_)
    N = X.shape[0]
    for k in range(2 * N - 1):
        i = k // 2
        if k % 2 == 0:
            x, y, z = X[i, 0], X[i, 1], X[i, 2]
        else:
            x = 0.5 * (X[i, 0] + X[i + 1, 0])
            y = 0.5 * (X[i, 1] + X[i + 1, 1])
            z = 0.5 * (X[i, 2] + X[i + 1, 2])
        for j in range(ns):
            if not keep_s[j] and sdf_point(x, y, z, sc[j:j + 1], sr[j:j + 1], bc, bh, br, 1, 0) < R:
                keep_s[j] = True
        for j in range(nbx):
            if not keep_b[j] and sdf_point(x, y, z, sc, sr, bc[j:j + 1], bh[j:j + 1], br[j:j + 1], 0, 1) < R:
                keep_b[j] = True
    si = np.nonzero(keep_s)[0]
    bi = np.nonzero(keep_b)[0]
    return sc[si].copy(), sr[si].copy(), bc[bi].copy(), bh[bi].copy(), br[bi].copy(), len(si), len(bi)


@nb.njit(**_JIT)
def chomp_kernel(X0, Ainv, iters, eta, lam, eps, rho, max_step, check_every, stop_when_free,
                 min_iters, spacing, record, cull_every, stall_iters, stall_tol, sc, sr, bc, bh, br, ns, nbx):
    """Run CHOMP from X0 (N, 3), endpoints fixed.

    Returns (X_last, X_free, found_free, iters_done, objective (iters_done + 1,)) where X_free is
    the latest checked iterate passing the dense check (clearance >= 0 at ``spacing``); the
    objective is recorded at every iteration when ``record`` is 2, at the first and last when 1,
    never when 0 (NaN where not recorded: a caller that reads no objective saves two evaluations).

    stall_iters > 0 gives up early: at a check iteration it >= stall_iters with no free iterate
    found, if the deepest penetration over the waypoints and midpoints (their least sdf - rho, as
    the gradient sees it) is still negative at its best so far and that best has risen by at most
    ``stall_tol`` over the last ``stall_iters`` iterations, the run stops (X_last is iterate it).
    0: never (every iterate as before).
    """
    N = X0.shape[0]
    n = N - 2
    dt = 1.0 / (N - 1)
    X = X0.copy()
    Xfree = X0.copy()
    found = False
    G = np.zeros((n, 3))
    D = np.zeros((n, 3))
    g = np.empty(3)
    obj = np.empty(iters + 1)
    best = np.empty(iters + 1)          # the best (least deep) penetration up to each iteration
    obj[0] = chomp_objective_kernel(X, lam, eps, rho, sc, sr, bc, bh, br, ns, nbx) if record else np.nan
    done = 0
    for it in range(iters + 1):
        if check_every > 0 and (it % check_every == 0 or it == iters):
            if _path_min_sdf(X, spacing, sc, sr, bc, bh, br, ns, nbx, rho) >= rho:
                Xfree[:] = X
                found = True
                if stop_when_free and it >= min_iters:
                    break
        if it == iters:
            break
        if cull_every > 0 and it % cull_every == 0:
            csc, csr, cbc, cbh, cbr, cns, cnb = _cull(X, eps + rho + (cull_every + 1) * max_step,
                                                      sc, sr, bc, bh, br, ns, nbx)
        elif cull_every <= 0 and it == 0:
            csc, csr, cbc, cbh, cbr, cns, cnb = sc, sr, bc, bh, br, ns, nbx
        deepest = np.inf
        # ---- functional gradient of the obstacle term at the interior waypoints
        for i in range(1, N - 1):
            vx = 0.5 * (X[i + 1, 0] - X[i - 1, 0]) / dt
            vy = 0.5 * (X[i + 1, 1] - X[i - 1, 1]) / dt
            vz = 0.5 * (X[i + 1, 2] - X[i - 1, 2]) / dt
            sp = math.sqrt(vx * vx + vy * vy + vz * vz)
            ax = (X[i + 1, 0] - 2 * X[i, 0] + X[i - 1, 0]) / (dt * dt)
            ay = (X[i + 1, 1] - 2 * X[i, 1] + X[i - 1, 1]) / (dt * dt)
            az = (X[i + 1, 2] - 2 * X[i, 2] + X[i - 1, 2]) / (dt * dt)
            # smoothness gradient (A xi + b) / dt, row i-1
            G[i - 1, 0] = lam * (2 * X[i, 0] - X[i - 1, 0] - X[i + 1, 0]) / dt
            G[i - 1, 1] = lam * (2 * X[i, 1] - X[i - 1, 1] - X[i + 1, 1]) / dt
            G[i - 1, 2] = lam * (2 * X[i, 2] - X[i - 1, 2] - X[i + 1, 2]) / dt
            d = sdf_grad_point(X[i, 0], X[i, 1], X[i, 2], csc, csr, cbc, cbh, cbr, cns, cnb, g) - rho
            deepest = min(deepest, d)
            c, dc = _cost(d, eps)
            if dc == 0.0 or sp == 0.0:
                continue
            hx, hy, hz = vx / sp, vy / sp, vz / sp
            gx, gy, gz = dc * g[0], dc * g[1], dc * g[2]
            pg = gx * hx + gy * hy + gz * hz
            pa = ax * hx + ay * hy + az * hz
            kx, ky, kz = (ax - pa * hx) / (sp * sp), (ay - pa * hy) / (sp * sp), (az - pa * hz) / (sp * sp)
            w = sp * dt
            G[i - 1, 0] += w * ((gx - pg * hx) - c * kx)
            G[i - 1, 1] += w * ((gy - pg * hy) - c * ky)
            G[i - 1, 2] += w * ((gz - pg * hz) - c * kz)
        # ---- segment midpoints: projected gradient, half to each interior neighbour
        for i in range(N - 1):
            ex, ey, ez = X[i + 1, 0] - X[i, 0], X[i + 1, 1] - X[i, 1], X[i + 1, 2] - X[i, 2]
            sl = math.sqrt(ex * ex + ey * ey + ez * ez)
            if sl == 0.0:
                continue
            d = sdf_grad_point(X[i, 0] + 0.5 * ex, X[i, 1] + 0.5 * ey, X[i, 2] + 0.5 * ez,
                               csc, csr, cbc, cbh, cbr, cns, cnb, g) - rho
            deepest = min(deepest, d)
            c, dc = _cost(d, eps)
            if dc == 0.0:
                continue
            hx, hy, hz = ex / sl, ey / sl, ez / sl
            gx, gy, gz = dc * g[0], dc * g[1], dc * g[2]
            pg = gx * hx + gy * hy + gz * hz
            w = 0.5 * sl                  # |x'| dt on this segment, split in two halves
            if i >= 1:
                G[i - 1, 0] += w * (gx - pg * hx)
                G[i - 1, 1] += w * (gy - pg * hy)
                G[i - 1, 2] += w * (gz - pg * hz)
            if i + 1 <= N - 2:
                G[i, 0] += w * (gx - pg * hx)
                G[i, 1] += w * (gy - pg * hy)
                G[i, 2] += w * (gz - pg * hz)
        best[it] = deepest if it == 0 else max(best[it - 1], deepest)
        if stall_iters > 0 and not found and it >= stall_iters and check_every > 0 and it % check_every == 0 \
                and best[it] < 0.0 and best[it] - best[it - stall_iters] <= stall_tol:
            break                        # no progress out of the obstacles: give up at iterate it
        # ---- covariant step D = (dt / eta) A^{-1} G, limited to max_step per waypoint
        big = 0.0
        for r in range(n):
            s0, s1, s2 = 0.0, 0.0, 0.0
            for k in range(n):
                a = Ainv[r, k]
                s0 += a * G[k, 0]
                s1 += a * G[k, 1]
                s2 += a * G[k, 2]
            D[r, 0] = s0 * dt / eta
            D[r, 1] = s1 * dt / eta
            D[r, 2] = s2 * dt / eta
            m = math.sqrt(D[r, 0] ** 2 + D[r, 1] ** 2 + D[r, 2] ** 2)
            if m > big:
                big = m
        scale = 1.0 if big <= max_step else max_step / big
        for r in range(n):
            for k in range(3):
                v = X[r + 1, k] - scale * D[r, k]
                X[r + 1, k] = min(1.0, max(-1.0, v))
        done = it + 1
        obj[done] = (chomp_objective_kernel(X, lam, eps, rho, sc, sr, bc, bh, br, ns, nbx) if record == 2
                     else np.nan)
    obj[done] = chomp_objective_kernel(X, lam, eps, rho, sc, sr, bc, bh, br, ns, nbx) if record else np.nan
    return X, Xfree, found, done, obj[:done + 1].copy()

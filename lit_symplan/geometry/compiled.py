"""Compiled (numba) geometry for the classical planners and bulk collision checks.

Same mathematics as ``sdf.py`` and ``resample.py`` (and tested against them to 1e-6):
the torch versions are the differentiable reference, these are the fast path. Scenes are
passed as plain float64 arrays via ``scene_arrays`` so kernels never touch Python objects.
Batched-scene kernels take the stacked arrays plus per-environment counts.
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..constants import MAX_CLEARANCE, ROBOT_RADIUS, SPACING
from .scene import Scene

_JIT = dict(cache=True, fastmath=False)


def scene_arrays(scene: Scene):
    """Unbatched scene -> contiguous float64 arrays (sc, sr, bc, bh, br)."""
    s = scene.to_numpy()
    if s.is_batched:
        raise ValueError("scene_arrays takes an unbatched scene; use batched_scene_arrays")
    return tuple(np.ascontiguousarray(a, dtype=np.float64) for a in
                 (s.sphere_centers.reshape(-1, 3), s.sphere_radii.reshape(-1), s.box_centers.reshape(-1, 3),
                  s.box_half_extents.reshape(-1, 3), s.box_rotations.reshape(-1, 3, 3)))


def batched_scene_arrays(scene: Scene):
    """Batched scene -> (sc (E,S,3), sr, bc, bh, br, ns (E,), nb (E,))."""
    s = scene.to_numpy()
    if not s.is_batched:
        s = Scene.stack([s])
    E = s.batch_shape[0]
    ns = np.full(E, s.n_spheres, np.int64) if s.sphere_count is None else np.asarray(s.sphere_count, np.int64)
    nbx = np.full(E, s.n_boxes, np.int64) if s.box_count is None else np.asarray(s.box_count, np.int64)
    arrs = tuple(np.ascontiguousarray(a, dtype=np.float64) for a in
                 (s.sphere_centers, s.sphere_radii, s.box_centers, s.box_half_extents, s.box_rotations))
    return arrs + (ns, nbx)


@nb.njit(**_JIT)
def sphere_distance(x, y, z, sc, sr, i):
    dx, dy, dz = x - sc[i, 0], y - sc[i, 1], z - sc[i, 2]
    return math.sqrt(dx * dx + dy * dy + dz * dz) - sr[i]


@nb.njit(**_JIT)
def sphere_gradient(x, y, z, sc, i, out):
    """Unit outward normal of sphere i at p (any unit vector, e_x, at the centre) into out[:3]."""
    dx, dy, dz = x - sc[i, 0], y - sc[i, 1], z - sc[i, 2]
    n = math.sqrt(dx * dx + dy * dy + dz * dz)
    if n > 0:
        out[0] = dx / n
        out[1] = dy / n
        out[2] = dz / n
    else:
        out[0] = 1.0
        out[1] = 0.0
        out[2] = 0.0


@nb.njit(**_JIT)
def _box_q(x, y, z, bc, bh, br, i):
    """local = R^T (p - c) (column j of R is box axis j) and q = |local| - h."""
    dx, dy, dz = x - bc[i, 0], y - bc[i, 1], z - bc[i, 2]
    l0 = br[i, 0, 0] * dx + br[i, 1, 0] * dy + br[i, 2, 0] * dz
    l1 = br[i, 0, 1] * dx + br[i, 1, 1] * dy + br[i, 2, 1] * dz
    l2 = br[i, 0, 2] * dx + br[i, 1, 2] * dy + br[i, 2, 2] * dz
    return l0, l1, l2, abs(l0) - bh[i, 0], abs(l1) - bh[i, 1], abs(l2) - bh[i, 2]


@nb.njit(**_JIT)
def box_distance(x, y, z, bc, bh, br, i):
    _, _, _, qx, qy, qz = _box_q(x, y, z, bc, bh, br, i)
    ox, oy, oz = max(qx, 0.0), max(qy, 0.0), max(qz, 0.0)
    return math.sqrt(ox * ox + oy * oy + oz * oz) + min(max(qx, max(qy, qz)), 0.0)


@nb.njit(**_JIT)
def box_gradient(x, y, z, bc, bh, br, i, out):
    """Gradient of box i's exact sdf at p into out[:3]: outside, the normalised positive part of
    q mapped back to the world; inside, the outward axis of the nearest face."""
    l0, l1, l2, qx, qy, qz = _box_q(x, y, z, bc, bh, br, i)
    ox, oy, oz = max(qx, 0.0), max(qy, 0.0), max(qz, 0.0)
    no = math.sqrt(ox * ox + oy * oy + oz * oz)
    if no > 0:
        g0, g1, g2 = ox / no, oy / no, oz / no
    else:
        g0, g1, g2 = 0.0, 0.0, 0.0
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
        out[r] = br[i, r, 0] * g0 + br[i, r, 1] * g1 + br[i, r, 2] * g2


@nb.njit(**_JIT)
def sdf_point(x, y, z, sc, sr, bc, bh, br, ns, nbx):
    best = np.inf
    for i in range(ns):
        best = min(best, sphere_distance(x, y, z, sc, sr, i))
    for i in range(nbx):
        best = min(best, box_distance(x, y, z, bc, bh, br, i))
    return best


@nb.njit(**_JIT)
def sdf_grad_point(x, y, z, sc, sr, bc, bh, br, ns, nbx, out):
    """Writes the closed-form gradient of the nearest primitive into out (3,); returns sdf.

    Distances first, then one gradient for the minimiser (the first one on ties)."""
    best, arg = nearest_obstacle(x, y, z, sc, sr, bc, bh, br, ns, nbx, None)
    nearest_gradient(arg, x, y, z, sc, bc, bh, br, ns, out)
    return best


@nb.njit(**_JIT)
def nearest_obstacle(x, y, z, sc, sr, bc, bh, br, ns, nbx, alive):
    """-> (sdf, index of its minimiser: spheres first, then boxes; -1 when none) at (x, y, z), the
    first minimiser on ties, over the obstacles ``alive`` (ns + nbx,) marks, or all of them (None:
    numba compiles that case without the test)."""
    best = np.inf
    arg = -1
    for i in range(ns):
        if alive is None or alive[i]:
            d = sphere_distance(x, y, z, sc, sr, i)
            if d < best:
                best, arg = d, i
    for i in range(nbx):
        if alive is None or alive[ns + i]:
            d = box_distance(x, y, z, bc, bh, br, i)
            if d < best:
                best, arg = d, ns + i
    return best, arg


@nb.njit(**_JIT)
def nearest_gradient(arg, x, y, z, sc, bc, bh, br, ns, out):
    """Writes the gradient of obstacle ``arg`` (spheres first, then boxes; -1: none, the unit x axis)
    at (x, y, z) into out (3,): the minimiser's gradient of the scene's sdf."""
    if arg < 0:
        out[0] = 1.0
        out[1] = 0.0
        out[2] = 0.0
    elif arg < ns:
        sphere_gradient(x, y, z, sc, arg, out)
    else:
        box_gradient(x, y, z, bc, bh, br, arg - ns, out)


@nb.njit(parallel=True, **_JIT)
def sdf_points(P, sc, sr, bc, bh, br):
    n = P.shape[0]
    out = np.empty(n)
    ns, nbx = sr.shape[0], bh.shape[0]
    for k in nb.prange(n):
        out[k] = sdf_point(P[k, 0], P[k, 1], P[k, 2], sc, sr, bc, bh, br, ns, nbx)
    return out


@nb.njit(parallel=True, **_JIT)
def sdf_grad_points(P, sc, sr, bc, bh, br):
    n = P.shape[0]
    d = np.empty(n)
    g = np.empty((n, 3))
    ns, nbx = sr.shape[0], bh.shape[0]
    for k in nb.prange(n):
        d[k] = sdf_grad_point(P[k, 0], P[k, 1], P[k, 2], sc, sr, bc, bh, br, ns, nbx, g[k])
    return d, g


@nb.njit(**_JIT)
def _path_min_sdf(path, spacing, sc, sr, bc, bh, br, ns, nbx, stop_below):
    """Min sdf over the polyline resampled at spacing (each segment into ceil(L/spacing) parts).

    Stops early once the value falls below stop_below (pass -inf for the exact minimum).
    """
    best = sdf_point(path[0, 0], path[0, 1], path[0, 2], sc, sr, bc, bh, br, ns, nbx)
    for i in range(path.shape[0] - 1):
        ax, ay, az = path[i, 0], path[i, 1], path[i, 2]
        ex, ey, ez = path[i + 1, 0] - ax, path[i + 1, 1] - ay, path[i + 1, 2] - az
        L = math.sqrt(ex * ex + ey * ey + ez * ez)
        n = max(1, int(math.ceil(L / spacing)))
        for j in range(1, n + 1):
            t = j / n
            d = sdf_point(ax + t * ex, ay + t * ey, az + t * ez, sc, sr, bc, bh, br, ns, nbx)
            if d < best:
                best = d
        if best < stop_below:
            return best
    return best


@nb.njit(parallel=True, **_JIT)
def paths_min_sdf(paths, spacing, sc, sr, bc, bh, br):
    """paths (B, N, 3) in one scene -> (B,) min sdf along each resampled path."""
    B = paths.shape[0]
    out = np.empty(B)
    ns, nbx = sr.shape[0], bh.shape[0]
    for b in nb.prange(B):
        out[b] = _path_min_sdf(paths[b], spacing, sc, sr, bc, bh, br, ns, nbx, -np.inf)
    return out


#: below this many paths (or sdf points, for the row kernels) a kernel runs on the calling thread:
#: waking numba's thread pool costs more than the work, and on a loaded machine a woken worker
#: that is not scheduled at once stalls the call (a batch-1 query checks one path at a time)
SERIAL_PATHS = 4
SERIAL_POINTS = 2048


@nb.njit(parallel=True, **_JIT)
def _paths_min_sdf_multi_parallel(paths, env, spacing, sc, sr, bc, bh, br, ns, nbx):
    B = paths.shape[0]
    out = np.empty(B)
    for b in nb.prange(B):
        e = env[b]
        out[b] = _path_min_sdf(paths[b], spacing, sc[e], sr[e], bc[e], bh[e], br[e], ns[e], nbx[e], -np.inf)
    return out


@nb.njit(**_JIT)
def _paths_min_sdf_multi_serial(paths, env, spacing, sc, sr, bc, bh, br, ns, nbx):
    B = paths.shape[0]
    out = np.empty(B)
    for b in range(B):
        e = env[b]
        out[b] = _path_min_sdf(paths[b], spacing, sc[e], sr[e], bc[e], bh[e], br[e], ns[e], nbx[e], -np.inf)
    return out


def paths_min_sdf_multi(paths, env, spacing, sc, sr, bc, bh, br, ns, nbx):
    """paths (B, N, 3) with env (B,) indexing stacked scenes (E, ...) -> (B,) min sdf (the same
    numbers on the calling thread for a few paths, on numba's threads for more)."""
    kernel = _paths_min_sdf_multi_serial if paths.shape[0] < SERIAL_PATHS else _paths_min_sdf_multi_parallel
    return kernel(paths, env, spacing, sc, sr, bc, bh, br, ns, nbx)


@nb.njit(**_JIT)
def segment_free(ax, ay, az, bx, by, bz, rho, sc, sr, bc, bh, br, ns, nbx, min_step):
    """Exact-up-to-min_step check that the swept robot sphere along a->b is free (sdf >= rho).

    Conservative advancement: sdf is 1-Lipschitz, so no obstacle lies within sdf(p) - rho of p
    and the robot may advance that far. Steps below min_step are taken as min_step, which is
    what bounds the work; the check is then as fine as a min_step resampling near contact.
    min_step must be positive (with 0 a grazing contact would never end the loop); a NaN
    anywhere counts as a collision rather than looping forever.
    """
    if not min_step > 0.0:
        raise ValueError("segment_free: min_step must be positive")
    ex, ey, ez = bx - ax, by - ay, bz - az
    L = math.sqrt(ex * ex + ey * ey + ez * ez)
    if not L == L:
        return False
    s = 0.0
    while True:
        t = s / L if L > 0 else 0.0
        d = sdf_point(ax + t * ex, ay + t * ey, az + t * ez, sc, sr, bc, bh, br, ns, nbx) - rho
        if not d >= 0.0:
            return False
        if s >= L:
            return True
        s = min(L, s + max(d, min_step))


def min_sdf_along_paths(paths, scene: Scene, spacing: float = SPACING):
    """Numpy front end: paths (B, N, 3) or (N, 3), one scene -> min sdf (B,) or scalar."""
    P = np.ascontiguousarray(paths, dtype=np.float64)
    single = P.ndim == 2
    if single:
        P = P[None]
    out = paths_min_sdf(P, float(spacing), *scene_arrays(scene))
    return out[0] if single else out


def clearance_multi(paths, env, scene: Scene, spacing: float = SPACING, rho: float = ROBOT_RADIUS):
    """paths (B, N, 3), env (B,) into a batched scene -> clearance (B,) = min sdf - rho, at most
    ``MAX_CLEARANCE`` (a scene without obstacles has sdf +inf; results files hold finite numbers)."""
    return clearance_rows(paths, env, batched_scene_arrays(scene), spacing, rho)


def clearance_rows(paths, env, arrs: tuple, spacing: float = SPACING, rho: float = ROBOT_RADIUS):
    """``clearance_multi`` with the batched scene's ``batched_scene_arrays`` given (a caller that
    checks many paths in one scene makes them once)."""
    P = np.ascontiguousarray(paths, dtype=np.float64)
    c = paths_min_sdf_multi(P, np.ascontiguousarray(env, dtype=np.int64), float(spacing), *arrs) - rho
    return np.minimum(c, MAX_CLEARANCE)


@nb.njit(**_JIT)
def _sdf_grad_row(P, e, sc, sr, bc, bh, br, ns, nbx, d, g):
    for k in range(P.shape[1]):
        d[e, k] = sdf_grad_point(P[e, k, 0], P[e, k, 1], P[e, k, 2], sc[e], sr[e], bc[e], bh[e], br[e],
                                 ns[e], nbx[e], g[e, k])
        if ns[e] + nbx[e] == 0:
            g[e, k, 0] = 0.0


@nb.njit(parallel=True, **_JIT)
def _sdf_grad_rows_parallel(P, sc, sr, bc, bh, br, ns, nbx):
    E, M = P.shape[0], P.shape[1]
    d = np.empty((E, M))
    g = np.empty((E, M, 3))
    for e in nb.prange(E):
        _sdf_grad_row(P, e, sc, sr, bc, bh, br, ns, nbx, d, g)
    return d, g


@nb.njit(**_JIT)
def _sdf_grad_rows_serial(P, sc, sr, bc, bh, br, ns, nbx):
    E, M = P.shape[0], P.shape[1]
    d = np.empty((E, M))
    g = np.empty((E, M, 3))
    for e in range(E):
        _sdf_grad_row(P, e, sc, sr, bc, bh, br, ns, nbx, d, g)
    return d, g


def sdf_grad_rows(P, sc, sr, bc, bh, br, ns, nbx):
    """P (E, M, 3) with row e in scene e of stacked arrays (E, ...) -> sdf (E, M), grad (E, M, 3).

    ``sdf_grad_point`` per point: the nearest primitive's closed-form gradient (0 in a row with
    no obstacle, where the distance is +inf, as torch's ``sdf_and_grad``). A few points (a batch-1
    query's waypoints) run on the calling thread, more on numba's threads: the same numbers."""
    small = P.shape[0] * P.shape[1] < SERIAL_POINTS
    return (_sdf_grad_rows_serial if small else _sdf_grad_rows_parallel)(P, sc, sr, bc, bh, br, ns, nbx)

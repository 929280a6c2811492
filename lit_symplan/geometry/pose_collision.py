"""Dense collision check of pose trajectories for the five-sphere body (numba).

Clearance of a pose path x (N, 7) in a scene:

    clearance(x) = min over samples s of the densified path, min_j  sdf(c_j(s)) - rho,

where segment i is split into n_i = max(1, ceil(d_i / spacing)) equal steps of its geodesic
parameter (linear position, slerp rotation) and d_i = |dp| + r_max * angle is the SE(3) bound
of ``poses.py``: no sphere centre moves more than ``spacing`` between samples, so the check is
as fine as the point-mass check at 0.01. Negative clearance is exactly "collides".
Same sample set as ``poses.densify`` (tested against it); sdf is the shared ``sdf_point``.
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..constants import ROBOT_RADIUS, SPACING
from .body import L_BODY_OFFSETS
from .compiled import batched_scene_arrays, sdf_point
from .scene import Scene

_JIT = dict(cache=True, fastmath=False)


@nb.njit(**_JIT)
def _body_min_sdf(px, py, pz, qw, qx, qy, qz, off, sc, sr, bc, bh, br, ns, nbx):
    """min_j sdf(p + R(q) o_j) for a (not necessarily normalised) quaternion."""
    n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    w, x, y, z = qw / n, qx / n, qy / n, qz / n
    r00, r01, r02 = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    r10, r11, r12 = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    r20, r21, r22 = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    best = np.inf
    for j in range(off.shape[0]):
        ox, oy, oz = off[j, 0], off[j, 1], off[j, 2]
        d = sdf_point(px + r00 * ox + r01 * oy + r02 * oz, py + r10 * ox + r11 * oy + r12 * oz,
                      pz + r20 * ox + r21 * oy + r22 * oz, sc, sr, bc, bh, br, ns, nbx)
        if d < best:
            best = d
    return best


@nb.njit(**_JIT)
def _slerp(aw, ax, ay, az, bw, bx, by, bz, t, out):
    """Shortest-arc slerp of unit quaternions into out (4,)."""
    dot = aw * bw + ax * bx + ay * by + az * bz
    if dot < 0.0:
        bw, bx, by, bz, dot = -bw, -bx, -by, -bz, -dot
    if dot > 0.9999995:
        ka, kb = 1.0 - t, t  # lerp + renormalise in _body_min_sdf
    else:
        th = math.acos(min(dot, 1.0))
        st = math.sin(th)
        ka, kb = math.sin((1.0 - t) * th) / st, math.sin(t * th) / st
    out[0] = ka * aw + kb * bw
    out[1] = ka * ax + kb * bx
    out[2] = ka * ay + kb * by
    out[3] = ka * az + kb * bz


@nb.njit(**_JIT)
def segment_steps(a, b, spacing, r_max):
    """n = max(1, ceil((|dp| + r_max * angle) / spacing)) for poses a, b (7,)."""
    dx, dy, dz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    dot = abs(a[3] * b[3] + a[4] * b[4] + a[5] * b[5] + a[6] * b[6])
    na = math.sqrt(a[3] * a[3] + a[4] * a[4] + a[5] * a[5] + a[6] * a[6])
    nb_ = math.sqrt(b[3] * b[3] + b[4] * b[4] + b[5] * b[5] + b[6] * b[6])
    ang = 2.0 * math.acos(min(dot / (na * nb_), 1.0))
    d = math.sqrt(dx * dx + dy * dy + dz * dz) + r_max * ang
    return max(1, int(math.ceil(d / spacing)))


@nb.njit(**_JIT)
def pose_path_min_sdf(path, off, spacing, r_max, sc, sr, bc, bh, br, ns, nbx, stop_below):
    """Min over the densified pose path (N, 7) of min_j sdf(c_j); stops below stop_below."""
    q = np.empty(4)
    p0 = path[0]
    best = _body_min_sdf(p0[0], p0[1], p0[2], p0[3], p0[4], p0[5], p0[6], off, sc, sr, bc, bh, br, ns, nbx)
    for i in range(path.shape[0] - 1):
        a, b = path[i], path[i + 1]
        n = segment_steps(a, b, spacing, r_max)
        for k in range(1, n + 1):
            t = k / n
            _slerp(a[3], a[4], a[5], a[6], b[3], b[4], b[5], b[6], t, q)
            d = _body_min_sdf(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2]),
                              q[0], q[1], q[2], q[3], off, sc, sr, bc, bh, br, ns, nbx)
            if d < best:
                best = d
        if best < stop_below:
            return best
    return best


@nb.njit(**_JIT)
def pose_segment_free(a, b, off, r_max, rho, sc, sr, bc, bh, br, ns, nbx, min_step):
    """Continuous check that the body sweeping the geodesic a -> b keeps min_j sdf >= rho.

    Conservative advancement in the geodesic parameter t in [0, 1]: every sphere centre moves
    at most D = |dp| + r_max * angle per unit t, and sdf is 1-Lipschitz, so with clearance
    c(t) = min_j sdf(c_j(t)) - rho no sphere can reach an obstacle before t + c(t) / D. Steps
    below min_step / D are taken as min_step / D (the check's resolution near contact).
    """
    q = np.empty(4)
    dx, dy, dz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    dot = abs(a[3] * b[3] + a[4] * b[4] + a[5] * b[5] + a[6] * b[6])
    D = math.sqrt(dx * dx + dy * dy + dz * dz) + r_max * 2.0 * math.acos(min(dot, 1.0))
    t = 0.0
    while True:
        _slerp(a[3], a[4], a[5], a[6], b[3], b[4], b[5], b[6], t, q)
        c = _body_min_sdf(a[0] + t * dx, a[1] + t * dy, a[2] + t * dz, q[0], q[1], q[2], q[3],
                          off, sc, sr, bc, bh, br, ns, nbx) - rho
        if c < 0.0:
            return False
        if t >= 1.0 or D <= 0.0:
            return True
        t = min(1.0, t + max(c, min_step) / D)


@nb.njit(parallel=True, **_JIT)
def pose_paths_min_sdf(paths, env, off, spacing, r_max, sc, sr, bc, bh, br, ns, nbx):
    """Pose paths (B, N, 7) (N = 1: single poses), path b in stacked scene env[b] -> (B,) min sdf."""
    out = np.empty(paths.shape[0])
    for b in nb.prange(paths.shape[0]):
        e = env[b]
        out[b] = pose_path_min_sdf(paths[b], off, spacing, r_max, sc[e], sr[e], bc[e], bh[e], br[e], ns[e],
                                   nbx[e],
                                   -np.inf)
    return out


# ---------------------------------------------------------------------------- front ends
def _paths(paths):
    P = np.ascontiguousarray(paths, dtype=np.float64)
    if P.shape[-1] != 7 or P.ndim < 2:
        raise ValueError(f"pose paths must have shape (..., N, 7), got {P.shape}")
    if not np.all(np.isfinite(P)):
        raise ValueError("pose paths contain NaN or inf")
    return P


def _offsets(offsets):
    off = np.ascontiguousarray(offsets, dtype=np.float64)
    return off, float(np.linalg.norm(off, axis=1).max())


def _clearance(P, env, scene: Scene, spacing: float, rho: float, offsets):
    """P (B, N, 7) in the scenes env (B,) of a batched scene (an unbatched one: env all 0)."""
    if spacing <= 0:
        raise ValueError(f"spacing must be positive, got {spacing}")
    off, r_max = _offsets(offsets)
    arrs = batched_scene_arrays(scene)
    env = np.zeros(len(P), np.int64) if env is None else np.ascontiguousarray(env, dtype=np.int64)
    if env.shape != P.shape[:1] or (env.size and (env.min() < 0 or env.max() >= arrs[0].shape[0])):
        raise ValueError(f"env indices {env.shape} must index the {arrs[0].shape[0]} scenes, one per path")
    return pose_paths_min_sdf(P, env, off, float(spacing), r_max, *arrs) - rho


def pose_clearance(paths, scene: Scene, spacing: float = SPACING, rho: float = ROBOT_RADIUS,
                   offsets=L_BODY_OFFSETS):
    """Clearance of pose paths (..., N, 7) in one scene -> (...): negative exactly on collision."""
    P = _paths(paths)
    return _clearance(P.reshape(-1, *P.shape[-2:]), None, scene, spacing, rho, offsets).reshape(P.shape[:-2])


def pose_clearance_multi(paths, env, scene: Scene, spacing: float = SPACING, rho: float = ROBOT_RADIUS,
                         offsets=L_BODY_OFFSETS):
    """paths (B, N, 7), env (B,) indices into a batched scene -> clearance (B,)."""
    return _clearance(_paths(paths), env, scene, spacing, rho, offsets)


def pose_free(paths, scene: Scene, spacing: float = SPACING, rho: float = ROBOT_RADIUS,
              offsets=L_BODY_OFFSETS):
    """(..., N, 7) -> (...) bool, True where the whole densified path keeps every sphere free."""
    return pose_clearance(paths, scene, spacing, rho, offsets) >= 0


def body_clearance(poses, scene: Scene, rho: float = ROBOT_RADIUS, offsets=L_BODY_OFFSETS, env=None):
    """Clearance of single poses (..., 7) -> (...): min_j sdf(c_j) - rho (a path of one pose);
    with env (B,) poses (B, 7) each in their scene of a batched scene."""
    P = np.ascontiguousarray(poses, dtype=np.float64)
    if P.shape[-1] != 7:
        raise ValueError(f"poses must have shape (..., 7), got {P.shape}")
    return _clearance(P.reshape(-1, 1, 7), env, scene, SPACING, rho, offsets).reshape(P.shape[:-1])

"""Poses in SE(3) as 7-vectors (x, y, z, qw, qx, qy, qz): checks, the metric, densification.

A pose trajectory is (..., N, 7); the path it traces is piecewise geodesic: straight in
position and slerp in orientation, both at constant rate on each segment (the paper's
gamma(x)). The geodesic from a start to a goal pose, the floor, is the space's
(``spaces.SE3Poses.geodesic``, ``spaces.geodesic_trajectory`` for numpy callers);
``interpolate_segment`` is its closed form inside one segment.
The SE(3) metric used throughout (resampling, densification, the OMPL range) is the one that
bounds how far any body sphere moves,

    d((p, q), (p', q')) = |p' - p| + r_max * angle(q, q'),    r_max = max_j |o_j|,

since |d/ds (p + R o_j)| <= |dp/ds| + |omega| |o_j| along a geodesic segment. Splitting a
segment into n = ceil(d / spacing) equal parts therefore moves no sphere centre more than
``spacing`` between consecutive samples (the dense check's densification rule).
"""
from __future__ import annotations

import numpy as np
import torch

from ..constants import N_WAYPOINTS, SPACING
from .body import L_BODY_MAX_OFFSET
from .so3 import quat_angle, quat_canonical, quat_normalize, slerp
from .validate import check_finite

POSE_DIM = 7
UNIT_TOL = 1e-4


def _torch(x):
    if isinstance(x, torch.Tensor):
        return x, False
    return torch.as_tensor(np.asarray(x, dtype=np.float64)), True


def split_pose(x):
    """(..., 7) -> position (..., 3), quaternion (..., 4)."""
    return x[..., :3], x[..., 3:]


def make_pose(p, q):
    if isinstance(p, torch.Tensor):
        return torch.cat([p, q.to(p.dtype)], -1)
    return np.concatenate([np.asarray(p, np.float64), np.asarray(q, np.float64)], -1)


def check_poses(name: str, x, n_waypoints: int | None = None, unit_tol: float = UNIT_TOL) -> None:
    """ValueError unless x is (..., [N,] 7), finite, with unit quaternions (to unit_tol)."""
    shp = tuple(np.shape(x))
    bad_n = n_waypoints is not None and (len(shp) < 2 or shp[-2] != n_waypoints)
    if len(shp) == 0 or shp[-1] != POSE_DIM or bad_n:
        want = f"(..., {n_waypoints}, 7)" if n_waypoints is not None else "(..., 7)"
        raise ValueError(f"{name} must be poses of shape {want} (x, y, z, qw, qx, qy, qz), got {shp}")
    check_finite(name, x)
    q = np.asarray(x.detach().cpu().numpy() if isinstance(x, torch.Tensor) else x)[..., 3:]
    err = np.abs(np.linalg.norm(q, axis=-1) - 1.0)
    if err.size and err.max() > unit_tol:
        raise ValueError(f"{name} holds non-unit quaternions (max | |q| - 1 | = {err.max():.3g})")


def pose_distance(a, b, r_max: float = L_BODY_MAX_OFFSET):
    """The SE(3) metric above. (..., 7) x (..., 7) -> (...)."""
    a, was_np = _torch(a)
    b, _ = _torch(b)
    d = torch.linalg.norm(b[..., :3] - a[..., :3], dim=-1) + r_max * quat_angle(a[..., 3:], b[..., 3:])
    return d.numpy() if was_np else d


def interpolate_segment(a, b, t):
    """Geodesic point between poses a, b (..., 7) at t (...,): lerp position, slerp rotation."""
    p = a[..., :3] + t[..., None] * (b[..., :3] - a[..., :3])
    return torch.cat([p, slerp(a[..., 3:], b[..., 3:], t)], -1)


def segment_counts(path, spacing: float = SPACING, r_max: float = L_BODY_MAX_OFFSET):
    """n_i = max(1, ceil(d(x_i, x_{i+1}) / spacing)) for a path (N, 7) -> (N-1,) ints."""
    if spacing <= 0:
        raise ValueError(f"spacing must be positive, got {spacing}")
    x, _ = _torch(path)
    d = pose_distance(x[:-1], x[1:], r_max)
    return torch.clamp(torch.ceil(d / spacing), min=1).long()


def densify(path, spacing: float = SPACING, r_max: float = L_BODY_MAX_OFFSET):
    """Torch reference of the dense check's sample set: (N, 7) -> (M, 7), endpoints kept."""
    x, was_np = _torch(path)
    if x.dim() != 2 or x.shape[0] < 2 or x.shape[1] != POSE_DIM:
        raise ValueError(f"densify takes one pose path (N>=2, 7), got {tuple(x.shape)}")
    n = segment_counts(x, spacing, r_max)
    out = [x[:1]]
    for i in range(x.shape[0] - 1):
        t = torch.arange(1, int(n[i]) + 1, dtype=x.dtype) / int(n[i])
        out.append(interpolate_segment(x[i].expand(len(t), 7), x[i + 1].expand(len(t), 7), t))
    r = torch.cat(out, 0)
    return r.numpy() if was_np else r


def resample_keep_vertices(path, n: int = N_WAYPOINTS, r_max: float = L_BODY_MAX_OFFSET):
    """Resample a pose path (N, 7), N <= n, to n waypoints tracing *exactly* the same curve.

    Every input vertex is kept; the n - N extra waypoints go to segments in proportion to
    their SE(3) length (largest-remainder rounding), evenly spaced in the segment's geodesic
    parameter. A sub-segment of a geodesic segment is the geodesic between its endpoints, so
    the traced path (and hence its collision status) is unchanged.
    """
    x, was_np = _torch(path)
    N = x.shape[0]
    if x.dim() != 2 or x.shape[1] != POSE_DIM or N < 2:
        raise ValueError(f"resample_keep_vertices takes one pose path (N>=2, 7), got {tuple(x.shape)}")
    if N > n:
        raise ValueError(f"path has {N} vertices, more than the {n} waypoints asked for")
    d = pose_distance(x[:-1], x[1:], r_max).numpy().astype(np.float64) + 1e-12
    extra = n - N
    share = d / d.sum() * extra
    k = np.floor(share).astype(int)
    rem = extra - k.sum()
    if rem > 0:
        k[np.argsort(-(share - k), kind="stable")[:rem]] += 1
    out = [x[:1]]
    for i in range(N - 1):
        parts = k[i] + 1
        t = torch.arange(1, parts + 1, dtype=x.dtype) / parts
        out.append(interpolate_segment(x[i].expand(parts, 7), x[i + 1].expand(parts, 7), t))
    r = torch.cat(out, 0)
    r[-1] = x[-1]
    assert r.shape[0] == n, r.shape
    return r.numpy() if was_np else r


def normalize_poses(x):
    """Renormalise the quaternion part (w >= 0 representative). (..., 7) -> (..., 7)."""
    t, was_np = _torch(x)
    q = quat_canonical(quat_normalize(t[..., 3:]))
    r = torch.cat([t[..., :3], q], -1)
    return r.numpy() if was_np else r


def reverse_trajectory(x):
    """The same path traced backwards (goal -> start)."""
    return x[..., ::-1, :].copy() if isinstance(x, np.ndarray) else torch.flip(x, dims=[-2])


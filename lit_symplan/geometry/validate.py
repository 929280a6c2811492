"""Boundary checks: bad input raises ValueError naming the problem (never a silent NaN)."""
from __future__ import annotations

import numpy as np
import torch

from ..constants import FRAME_MIN_LENGTH, N_WAYPOINTS, WORKSPACE_HIGH, WORKSPACE_LOW

WORKSPACE_TOL = 0.1    # queries this far outside the cube are still accepted


def to_numpy(x):
    """A torch tensor (detached, on the CPU) or array-like as a numpy array."""
    if isinstance(x, torch.Tensor):
        return x.detach().cpu().numpy()
    return np.asarray(x)


def check_finite(name: str, x) -> None:
    a = to_numpy(x)
    if not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0].tolist()
        raise ValueError(f"{name} contains NaN or inf (first at index {bad})")


def check_points(name: str, x, last: int = 3) -> None:
    shp = tuple(np.shape(x))
    if len(shp) == 0 or shp[-1] != last:
        raise ValueError(f"{name} must have last dimension {last}, got shape {tuple(np.shape(x))}")
    check_finite(name, x)


def check_trajectory(name: str, x, n_waypoints: int | None = N_WAYPOINTS, dim: int = 3) -> None:
    shp = tuple(np.shape(x))
    if len(shp) < 2 or shp[-1] != dim or (n_waypoints is not None and shp[-2] != n_waypoints):
        want = f"(..., {n_waypoints if n_waypoints is not None else 'N'}, {dim})"
        raise ValueError(f"{name} must have shape {want}, got {shp}")
    check_finite(name, x)


def check_in_workspace(name: str, x, tol: float = WORKSPACE_TOL) -> None:
    """Points (..., 3) must be finite and inside the workspace cube, give or take ``tol``."""
    check_points(name, x)
    a = to_numpy(x)
    lo, hi = WORKSPACE_LOW - tol, WORKSPACE_HIGH + tol
    out = (a < lo) | (a > hi)
    if np.any(out):
        i = np.argwhere(out)[0].tolist()
        raise ValueError(f"{name} is outside the workspace [{WORKSPACE_LOW:g}, {WORKSPACE_HIGH:g}]^3 "
                         f"(tolerance {tol:g}): {float(a[tuple(i)]):.3g} at index {i}")


def check_count(name: str, n, minimum: int = 1) -> int:
    """An integer >= minimum (not a float, not a bool) -> int; ValueError naming it otherwise."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise ValueError(f"{name} must be an integer >= {minimum}, got {n!r}")
    if n < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {n}")
    return int(n)


def check_bounded(name: str, n, maximum: int, bound: str, minimum: int = 1) -> int:
    """check_count, and at most ``maximum``; the error names the bound (``bound``, its name in
    lit_symplan/constants.py), so a size without a sensible limit is refused in one line."""
    n = check_count(name, n, minimum)
    if n > maximum:
        raise ValueError(f"{name} must be <= {maximum} ({bound} in lit_symplan/constants.py), got {n}")
    return n


def check_query(start, goal, min_length: float = FRAME_MIN_LENGTH) -> None:
    check_points("start", start)
    check_points("goal", goal)
    l = np.linalg.norm(to_numpy(goal) - to_numpy(start), axis=-1)
    if np.any(l < min_length):
        raise ValueError(f"degenerate query: |goal - start| = {float(np.min(l)):.3g} < {min_length:g}, "
                         "start and goal (nearly) coincide so the query defines no frame")


def check_scene(scene, atol: float = 1e-6) -> None:
    s = scene.to_numpy()
    for k in ("sphere_centers", "sphere_radii", "box_centers", "box_half_extents", "box_rotations"):
        check_finite(f"scene.{k}", getattr(s, k))
    if s.sphere_centers.shape[-1] != 3 or s.sphere_centers.shape[:-1] != s.sphere_radii.shape:
        raise ValueError(f"scene.sphere_centers {s.sphere_centers.shape} and sphere_radii "
                         f"{s.sphere_radii.shape} disagree")
    if s.box_rotations.shape[-2:] != (3, 3) or s.box_centers.shape != s.box_half_extents.shape:
        raise ValueError("scene box arrays have inconsistent shapes: centers "
                         f"{s.box_centers.shape}, half_extents {s.box_half_extents.shape}, "
                         f"rotations {s.box_rotations.shape}")
    if s.box_rotations.shape[:-2] != s.box_centers.shape[:-1]:
        raise ValueError(f"scene has {s.box_rotations.shape[:-2]} box rotations for "
                         f"{s.box_centers.shape[:-1]} box centres")
    for k, n in (("sphere_count", s.n_spheres), ("box_count", s.n_boxes)):
        c = getattr(s, k)
        if c is not None and (np.any(np.asarray(c) < 0) or np.any(np.asarray(c) > n)):
            raise ValueError(f"scene.{k} {np.asarray(c).tolist()} out of range 0..{n}")
    if np.any(s.sphere_radii < 0):
        raise ValueError(f"scene has a negative sphere radius ({float(s.sphere_radii.min()):.3g})")
    if np.any(s.box_half_extents < 0):
        raise ValueError(f"scene has a negative box half extent ({float(s.box_half_extents.min()):.3g})")
    real_s = np.ones(s.sphere_radii.shape, bool) if s.sphere_mask is None else s.sphere_mask
    real_b = np.ones(s.box_half_extents.shape[:-1], bool) if s.box_mask is None else s.box_mask
    if np.any(s.sphere_radii[real_s] <= 0):
        raise ValueError("scene has a sphere of zero radius (padding needs sphere_count)")
    if np.any(s.box_half_extents[real_b] <= 0):
        raise ValueError("scene has a box with a zero half extent (padding needs box_count)")
    R = s.box_rotations[real_b]
    if R.size:
        err = np.abs(np.swapaxes(R, -1, -2) @ R - np.eye(3)).max()
        if err > atol:
            raise ValueError(f"scene.box_rotations are not orthonormal (max |R^T R - I| = {err:.3g})")
        det = np.linalg.det(R)
        if np.any(det < 0):
            raise ValueError("scene.box_rotations contain a reflection (det < 0)")

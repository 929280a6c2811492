"""Dense resampling of the waypoint polyline, clearance and the collision-free mask.

The canonical rule (shared with ``compiled.py``): segment i of length L_i is split into
n_i = max(1, ceil(L_i / spacing)) equal parts, samples at j / n_i, j = 0..n_i, endpoints kept.
Every point of the polyline is then within spacing/2 of a sample, and since sdf is
1-Lipschitz the check differs from the continuous one by at most a spacing/2 change of rho.
Clearance = min over samples of sdf - rho: negative exactly when the path collides.
"""
from __future__ import annotations

import math

import numpy as np
import torch

from ..constants import ROBOT_RADIUS, SPACING
from .scene import Scene
from .sdf import sdf
from .validate import check_finite


def resample_path(path, spacing: float = SPACING):
    """One path (N, 3) -> its resampled polyline (M, 3), endpoints kept (numpy or torch)."""
    if spacing <= 0:
        raise ValueError(f"spacing must be positive, got {spacing}")
    was_np = not isinstance(path, torch.Tensor)
    p = torch.as_tensor(np.asarray(path, dtype=np.float64)) if was_np else path
    if p.dim() != 2 or p.shape[0] < 2:
        raise ValueError(f"resample_path takes one path of shape (N>=2, D), got {tuple(p.shape)}")
    check_finite("path", p)
    seg = p[1:] - p[:-1]
    L = torch.linalg.norm(seg, dim=-1)
    out = [p[:1]]
    for i in range(seg.shape[0]):
        n = max(1, int(math.ceil(float(L[i]) / spacing)))
        t = torch.arange(1, n + 1, dtype=p.dtype, device=p.device) / n
        out.append(p[i] + t[:, None] * seg[i])
    r = torch.cat(out, 0)
    return r.numpy() if was_np else r


def resample_paths_padded(paths: torch.Tensor, spacing: float = SPACING) -> torch.Tensor:
    """Batched resampling (..., N, 3) -> (..., 1 + (N-1) * n_max, 3), same sample set per path.

    Each segment uses its own n_i; slots past n_i repeat the segment's end point, so the set
    of distinct samples equals ``resample_path``'s and a min over it is identical.
    """
    seg = paths[..., 1:, :] - paths[..., :-1, :]                                # (..., N-1, 3)
    L = torch.linalg.norm(seg, dim=-1)
    n = torch.clamp(torch.ceil(L / spacing), min=1)                             # (..., N-1)
    n_max = int(n.max().item()) if n.numel() else 1
    j = torch.arange(1, n_max + 1, dtype=paths.dtype, device=paths.device)
    t = torch.minimum(j, n[..., None]) / n[..., None]                            # (..., N-1, n_max)
    pts = paths[..., :-1, None, :] + t[..., None] * seg[..., None, :]           # (..., N-1, n_max, 3)
    pts = pts.reshape(*paths.shape[:-2], -1, 3)
    return torch.cat([paths[..., :1, :], pts], dim=-2)


def path_clearance(paths, scene: Scene, spacing: float = SPACING, rho: float = ROBOT_RADIUS,
                   chunk: int = 256, validate: bool = True):
    """Clearance of paths (..., N, 3) in a scene: min over the resampled path of sdf - rho.
    The scene is validated first unless ``validate=False`` (the caller did).

    Torch in, torch out (differentiable almost everywhere); numpy in, numpy out. A batched
    scene (E, ...) pairs with paths (E, ..., N, 3). Large batches go through in chunks.
    """
    was_np = not isinstance(paths, torch.Tensor)
    x = torch.as_tensor(np.asarray(paths, dtype=np.float64)) if was_np else paths
    if x.dim() < 2 or x.shape[-1] != 3:
        raise ValueError(f"paths must have shape (..., N, 3), got {tuple(x.shape)}")
    check_finite("paths", x)
    if validate:
        scene.validate()
    if scene.is_batched:
        E = scene.batch_shape[0]
        flat = x.reshape(E, -1, *x.shape[-2:])
        res = []
        for e in range(E):
            res.append(path_clearance(flat[e], scene[e] if scene.sphere_count is not None else
                                      _index(scene, e), spacing, rho, chunk, validate=False))
        out = torch.stack(res, 0).reshape(x.shape[:-2])
    else:
        flat = x.reshape(-1, *x.shape[-2:])
        parts = []
        for i in range(0, flat.shape[0], chunk):
            dense = resample_paths_padded(flat[i:i + chunk], spacing)
            parts.append(sdf(dense, scene, validate=False).amin(-1) - rho)
        out = torch.cat(parts, 0).reshape(x.shape[:-2]) if parts else x.new_zeros(x.shape[:-2])
    return out.numpy() if was_np else out


def _index(scene: Scene, e: int) -> Scene:
    return Scene(*(getattr(scene, k)[e] for k in
                   ("sphere_centers", "sphere_radii", "box_centers", "box_half_extents", "box_rotations")))


def collision_free(paths, scene: Scene, spacing: float = SPACING, rho: float = ROBOT_RADIUS):
    """(..., N, 3) -> (...) bool: True where the whole resampled path has sdf >= rho."""
    c = path_clearance(paths, scene, spacing, rho)
    return c >= 0

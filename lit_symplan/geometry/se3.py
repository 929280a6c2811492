"""Rigid motions T = (R, t) acting on points, free vectors, scenes and trajectories."""
from __future__ import annotations

import torch

from .frames import _expand_frame, _mv, transform_scene
from .scene import Scene


def random_rotation(generator: torch.Generator | None = None, batch: tuple = (), dtype=torch.float64):
    """Uniform (Haar) rotations (*batch, 3, 3) from unit quaternions."""
    q = torch.randn(*batch, 4, generator=generator, dtype=dtype)
    q = q / torch.linalg.norm(q, dim=-1, keepdim=True)
    return quat_to_matrix(q)


def quat_to_matrix(q: torch.Tensor) -> torch.Tensor:
    """Unit quaternion (w, x, y, z) (..., 4) -> rotation (..., 3, 3)."""
    w, x, y, z = q.unbind(-1)
    return torch.stack([
        torch.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        torch.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        torch.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def random_rigid_motion(generator: torch.Generator | None = None, batch: tuple = (),
                        translation_scale: float = 1.0, dtype=torch.float64):
    """(R (*batch,3,3) Haar-uniform, t (*batch,3) ~ N(0, scale^2))."""
    R = random_rotation(generator, batch, dtype)
    t = translation_scale * torch.randn(*batch, 3, generator=generator, dtype=dtype)
    return R, t


def apply_points(R, t, p):
    """T p = R p + t for points p (B, *, 3) with R (B,3,3), t (B,3) (or unbatched)."""
    Rb, tb = _expand_frame(R, t, p)
    return _mv(Rb, p) + tb


def apply_vectors(R, v):
    Rb, _ = _expand_frame(R, R[..., 0], v)
    return _mv(Rb, v)


def apply_scene(R, t, scene: Scene) -> Scene:
    return transform_scene(scene, R, t)


def apply_trajectory(R, t, x):
    """Waypointwise action on trajectories x (B, N, 3): (Tx)_i = T p_i."""
    return apply_points(R, t, x)

"""The query frame of the paper (Sec. 3.2, Eqs. second-axis and reduction).

    m = (s + g)/2,  l = |g - s| > 0,  u = (g - s)/l
    k = argmin_i |u_i|,  n = (u x e_k)/|u x e_k|,  R^T = [u  n  u x n]
    Phi(p) = R (p - m),   Phi(s) = (-l/2, 0, 0),  Phi(g) = (+l/2, 0, 0)

Points transform by Phi, free vectors (velocities, box axes) by R alone, radii and half
extents not at all. |u x e_k|^2 = 1 - u_k^2 >= 2/3, so the frame is well conditioned for
every direction; only l -> 0 is degenerate, and that raises ValueError.
``roll(theta)`` is R_1(theta), the residual SO(2) left in the frame (Proposition 1).
All functions take torch (any float dtype, batched over leading dims) or numpy.
"""
from __future__ import annotations

import numpy as np
import torch

from ..constants import FRAME_MIN_LENGTH
from .scene import Scene
from .validate import check_query


def _t(x, dtype=None):
    if isinstance(x, torch.Tensor):
        return x, False
    return torch.as_tensor(np.asarray(x, dtype=np.float64) if dtype is None else x, dtype=dtype), True


def _out(x, numpy: bool):
    return x.numpy() if numpy else x


def query_frame(start, goal, min_length: float = FRAME_MIN_LENGTH, validate: bool = True):
    """(start, goal) (..., 3) -> R (..., 3, 3), m (..., 3), l (...). Raises on l < min_length."""
    s, was_np = _t(start)
    g, _ = _t(goal)
    g = g.to(s.dtype)
    if validate:
        check_query(s, g, min_length)
    m = 0.5 * (s + g)
    d = g - s
    l = torch.linalg.norm(d, dim=-1)
    u = d / l[..., None]
    k = u.abs().argmin(-1)                                          # least-aligned world axis
    e_k = torch.nn.functional.one_hot(k, 3).to(u.dtype)
    n = torch.linalg.cross(u, e_k)
    n = n / torch.linalg.norm(n, dim=-1, keepdim=True)
    w = torch.linalg.cross(u, n)
    R = torch.stack([u, n, w], dim=-2)                              # rows: R^T = [u n w]
    return _out(R, was_np), _out(m, was_np), _out(l, was_np)


def roll(theta):
    """R_1(theta): rotation by theta about the first axis. theta (...) -> (..., 3, 3)."""
    th, was_np = _t(theta)
    c, s = torch.cos(th), torch.sin(th)
    o, z = torch.ones_like(th), torch.zeros_like(th)
    R = torch.stack([torch.stack([o, z, z], -1),
                     torch.stack([z, c, -s], -1),
                     torch.stack([z, s, c], -1)], -2)
    return _out(R, was_np)


def _mv(R, v):
    """R (..., 3, 3) applied to vectors v (..., *, 3) sharing R's batch dims.

    The usual case, R's batch dims a prefix of v's followed by singletons (``_expand_frame``), is one
    batched matrix product (v @ R^T per batch entry), a third faster than the einsum at the
    sizes the sampler sees every step; anything else broadcasts through the einsum."""
    batch = R.shape[:-2]
    lead = len(batch)
    while lead and batch[lead - 1] == 1:
        lead -= 1
    if lead == 0 and len(batch) <= v.dim() - 1:                     # one R for every vector
        return v @ R.reshape(3, 3).transpose(0, 1)
    if lead and len(batch) == v.dim() - 1 and batch[:lead] == v.shape[:lead]:   # einsum's broadcast, as bmm
        n = v.shape[:lead].numel()
        R2 = R.reshape(n, 3, 3)
        return (v.reshape(n, -1, 3) @ R2.transpose(1, 2)).reshape(v.shape)
    return torch.einsum("...ij,...j->...i", R, v)


def _expand_frame(R, m, x):
    """Insert singleton dims so R (B,3,3), m (B,3) broadcast over x (B, *, 3)."""
    extra = x.dim() - m.dim()
    Rb = R.reshape(R.shape[:-2] + (1,) * extra + (3, 3))
    mb = m.reshape(m.shape[:-1] + (1,) * extra + (3,))
    return Rb, mb


def to_frame_points(p, R, m):
    """World points p (B, *, 3) -> frame points R (p - m)."""
    Rb, mb = _expand_frame(R, m, p)
    return _mv(Rb, p - mb)


def from_frame_points(p_f, R, m):
    """Frame points -> world: R^T p_f + m."""
    Rb, mb = _expand_frame(R, m, p_f)
    return _mv(Rb.transpose(-1, -2), p_f) + mb


def to_frame_vectors(v, R):
    """Free vectors (velocities, box axes) by R alone."""
    Rb, _ = _expand_frame(R, R[..., 0], v)
    return _mv(Rb, v)


def from_frame_vectors(v_f, R):
    Rb, _ = _expand_frame(R, R[..., 0], v_f)
    return _mv(Rb.transpose(-1, -2), v_f)


def transform_scene(scene: Scene, R, t) -> Scene:
    """Apply p -> R p + t to a (torch) scene: centres as points, box axes by R, sizes fixed.

    R (3,3) / t (3,) for an unbatched scene, or (E,3,3) / (E,3) for a batch of E scenes.
    """
    dtype = R.dtype if isinstance(R, torch.Tensor) else torch.float64
    sc = scene if scene.is_torch else scene.to_torch(dtype=dtype)
    R = torch.as_tensor(R, dtype=sc.sphere_centers.dtype, device=sc.sphere_centers.device)
    t = torch.as_tensor(t, dtype=R.dtype, device=R.device)
    def pts(x):
        Rb, tb = _expand_frame(R, t, x)
        return _mv(Rb, x) + tb
    Rb = R.reshape(R.shape[:-2] + (1,) * (sc.box_rotations.dim() - R.dim()) + (3, 3))
    return Scene(pts(sc.sphere_centers), sc.sphere_radii, pts(sc.box_centers), sc.box_half_extents,
                 Rb @ sc.box_rotations, sc.sphere_count, sc.box_count)


def scene_to_frame(scene: Scene, R, m) -> Scene:
    """World scene -> frame scene under Phi(p) = R (p - m): t = -R m."""
    return transform_scene(scene, R, -_mv(R, m))


def scene_from_frame(scene_f: Scene, R, m) -> Scene:
    return transform_scene(scene_f, R.transpose(-1, -2), m)


class QueryFrame:
    """Phi_P for a batch of queries, with its inverse. start, goal (B, 3) or (3,)."""

    def __init__(self, start, goal, min_length: float = FRAME_MIN_LENGTH):
        s, self._np = _t(start)
        g, _ = _t(goal)
        self.R, self.m, self.l = query_frame(s, g.to(s.dtype), min_length)

    def points(self, p):
        return to_frame_points(p, self.R, self.m)

    def points_to_world(self, p_f):
        return from_frame_points(p_f, self.R, self.m)

    def vectors(self, v):
        return to_frame_vectors(v, self.R)

    def vectors_to_world(self, v_f):
        return from_frame_vectors(v_f, self.R)

    def scene(self, scene: Scene) -> Scene:
        return scene_to_frame(scene, self.R, self.m)

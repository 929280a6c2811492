"""Unit quaternions q = (w, x, y, z) for rotations: products, slerp, exp/log, geodesic angle.

Conventions (shared with ``lit_symplan.geometry.se3.quat_to_matrix``): q and -q are the same
rotation; ``quat_mul(a, b)`` is the rotation "b then a" (R(a b) = R(a) R(b)). Angular
velocities are *spatial* (world-frame): a curve q(t) = exp(t w) q0 turns at omega = w, so a
left multiplication q -> r q of the whole curve maps omega -> R(r) omega, a free vector.

    exp(w)      = (cos(|w|/2), sin(|w|/2) w/|w|)        rotation vector w in R^3
    log(q)      = 2 atan2(|v|, w) v/|v|   (q with w >= 0, angle in [0, pi])
    angle(a, b) = 2 acos(|<a, b>|)                      geodesic distance on SO(3)
    slerp(a, b, t) = exp(t log(b a^-1)) a               (shortest arc: b sign-aligned to a)

All functions are torch (any float dtype, broadcasting over leading dims) unless named _np.
Small angles use series expansions so gradients and values stay finite at w = 0.
"""
from __future__ import annotations

import numpy as np
import torch

from .se3 import quat_to_matrix

__all__ = ["quat_mul", "quat_conj", "quat_normalize", "quat_canonical", "quat_exp", "quat_log",
           "quat_angle", "slerp", "matrix_to_quat", "quat_to_matrix", "random_quaternion",
           "quat_apply", "random_quaternion_np", "quat_to_matrix_np"]


def quat_mul(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Hamilton product a b, (..., 4) x (..., 4) -> (..., 4)."""
    aw, ax, ay, az = a.unbind(-1)
    bw, bx, by, bz = b.unbind(-1)
    return torch.stack([aw * bw - ax * bx - ay * by - az * bz,
                        aw * bx + ax * bw + ay * bz - az * by,
                        aw * by - ax * bz + ay * bw + az * bx,
                        aw * bz + ax * by - ay * bx + az * bw], -1)


def quat_conj(q: torch.Tensor) -> torch.Tensor:
    return q * q.new_tensor([1.0, -1.0, -1.0, -1.0])


def quat_normalize(q: torch.Tensor) -> torch.Tensor:
    return q / torch.linalg.norm(q, dim=-1, keepdim=True)


def quat_canonical(q: torch.Tensor) -> torch.Tensor:
    """The representative with w >= 0 (the sign is a double cover, not a different rotation)."""
    return torch.where(q[..., :1] < 0, -q, q)


def quat_exp(w: torch.Tensor) -> torch.Tensor:
    """Rotation vector (..., 3) -> unit quaternion (..., 4)."""
    th = torch.linalg.norm(w, dim=-1, keepdim=True)
    small = th < 1e-6
    th_safe = torch.where(small, torch.ones_like(th), th)
    # sin(th/2)/th -> 1/2 - th^2/48 near 0
    k = torch.where(small, 0.5 - th * th / 48.0, torch.sin(0.5 * th_safe) / th_safe)
    return torch.cat([torch.cos(0.5 * th), k * w], -1)


def quat_log(q: torch.Tensor) -> torch.Tensor:
    """Unit quaternion (..., 4) -> rotation vector (..., 3) with angle in [0, pi]."""
    q = quat_canonical(q)
    w, v = q[..., :1], q[..., 1:]
    s = torch.linalg.norm(v, dim=-1, keepdim=True)
    small = s < 1e-6
    s_safe = torch.where(small, torch.ones_like(s), s)
    ang = 2.0 * torch.atan2(s, w)
    # 2 atan2(s, w)/s -> 2/w (1 - s^2/(3 w^2)) near s = 0 (w ~ 1 there)
    k = torch.where(small, 2.0 / w.clamp_min(1e-12) * (1 - s * s / (3 * w * w).clamp_min(1e-12)),
                    ang / s_safe)
    return k * v


def quat_angle(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Geodesic angle between the rotations a and b, in [0, pi]. (..., 4) -> (...)."""
    return torch.linalg.norm(quat_log(quat_mul(b, quat_conj(a))), dim=-1)


def slerp(a: torch.Tensor, b: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
    """Geodesic interpolation a -> b at t (broadcast: t (...) against a, b (..., 4))."""
    w = quat_log(quat_mul(b, quat_conj(a)))                       # spatial rotation vector a -> b
    return quat_mul(quat_exp(t[..., None] * w), a)


def quat_apply(q: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """Rotate vectors v (..., 3) by q (..., 4)."""
    return torch.einsum("...ij,...j->...i", quat_to_matrix(q), v)


def matrix_to_quat(R: torch.Tensor) -> torch.Tensor:
    """Rotation (..., 3, 3) -> unit quaternion (..., 4), w >= 0 (Shepperd's stable branch)."""
    m = R
    tr = m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2]
    cand = torch.stack([
        torch.stack([1 + tr, m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0],
                     m[..., 1, 0] - m[..., 0, 1]], -1),
        torch.stack([m[..., 2, 1] - m[..., 1, 2], 1 + m[..., 0, 0] - m[..., 1, 1] - m[..., 2, 2],
                     m[..., 0, 1] + m[..., 1, 0], m[..., 0, 2] + m[..., 2, 0]], -1),
        torch.stack([m[..., 0, 2] - m[..., 2, 0], m[..., 0, 1] + m[..., 1, 0],
                     1 - m[..., 0, 0] + m[..., 1, 1] - m[..., 2, 2], m[..., 1, 2] + m[..., 2, 1]], -1),
        torch.stack([m[..., 1, 0] - m[..., 0, 1], m[..., 0, 2] + m[..., 2, 0], m[..., 1, 2] + m[..., 2, 1],
                     1 - m[..., 0, 0] - m[..., 1, 1] + m[..., 2, 2]], -1),
    ], -2)                                                        # (..., 4 candidates, 4)
    diag = torch.stack([1 + tr, 1 + m[..., 0, 0] - m[..., 1, 1] - m[..., 2, 2],
                        1 - m[..., 0, 0] + m[..., 1, 1] - m[..., 2, 2],
                        1 - m[..., 0, 0] - m[..., 1, 1] + m[..., 2, 2]], -1)
    i = diag.argmax(-1)
    q = torch.gather(cand, -2, i[..., None, None].expand(*i.shape, 1, 4)).squeeze(-2)
    return quat_canonical(quat_normalize(q))


def random_quaternion(generator: torch.Generator | None = None, batch: tuple = (),
                      dtype=torch.float64) -> torch.Tensor:
    """Haar-uniform rotations as unit quaternions (*batch, 4) (normalised Gaussians)."""
    q = torch.randn(*batch, 4, generator=generator, dtype=dtype)
    return quat_normalize(q)


def random_quaternion_np(rng: np.random.Generator, n: int) -> np.ndarray:
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quat_to_matrix_np(q) -> np.ndarray:
    return quat_to_matrix(torch.as_tensor(np.asarray(q, np.float64))).numpy()

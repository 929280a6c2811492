"""The data mechanism of paper Sec. 3.4: train on randomly moved copies of each problem.

Both act on a training batch (paths (B,64,3), start, goal (B,3), scene batched over B) in the
world frame, moving paths, endpoints and obstacles by one rigid motion per row, p -> Q p + t
(obstacle centres as points, box axes by Q, sizes unchanged), so every feasible path stays
feasible for its moved task (paper Eq. equivariance).

SE3Augmentation: Q Haar-uniform, t ~ N(0, translation_scale^2 I) (for the world frame).
RollAugmentation: Q = R_P^T R_1(theta) R_P about the start-goal axis through m, theta uniform;
s and g are fixed, so in the reduced frame this is exactly R_1(theta) on paths and obstacles.
"""
from __future__ import annotations

import math

import torch

from ..geometry.frames import query_frame, roll, transform_scene
from ..geometry.se3 import apply_points, random_rigid_motion


def _move(batch: dict, Q: torch.Tensor, t: torch.Tensor) -> dict:
    out = dict(batch)
    out["paths"] = apply_points(Q, t, batch["paths"])
    out["start"] = apply_points(Q, t, batch["start"])
    out["goal"] = apply_points(Q, t, batch["goal"])
    out["scene"] = transform_scene(batch["scene"], Q, t)
    # rows whose paths were pinned to their endpoints stay pinned exactly (not to rounding)
    x = out["paths"]
    for i, key in ((0, "start"), (-1, "goal")):
        pinned = (batch["paths"][:, i] == batch[key]).all(-1, keepdim=True)
        x[:, i] = torch.where(pinned, out[key], x[:, i])
    return out


class SE3Augmentation:
    """Random SE(3) motion of the whole problem, one per row."""

    def __init__(self, translation_scale: float = 0.5):
        if translation_scale < 0:
            raise ValueError(f"translation_scale must be >= 0, got {translation_scale}")
        self.translation_scale = float(translation_scale)

    def __call__(self, batch: dict, generator: torch.Generator | None = None) -> dict:
        x = batch["paths"]
        Q, t = random_rigid_motion(generator, (x.shape[0],), self.translation_scale, dtype=torch.float64)
        return _move(batch, Q.to(x), t.to(x))

    def __repr__(self) -> str:
        return f"SE3Augmentation(translation_scale={self.translation_scale})"


class RollAugmentation:
    """Random roll about the start-goal axis: R_1(theta) in the reduced frame."""

    def __call__(self, batch: dict, generator: torch.Generator | None = None) -> dict:
        x = batch["paths"]
        s, g = batch["start"], batch["goal"]
        theta = 2 * math.pi * torch.rand(x.shape[0], generator=generator, dtype=torch.float64)
        R, m, _ = query_frame(s.double(), g.double())
        Q = R.transpose(-1, -2) @ roll(theta) @ R                          # (B, 3, 3)
        t = m - torch.einsum("bij,bj->bi", Q, m)                          # fixes the axis through m
        return _move(batch, Q.to(x), t.to(x))

    def __repr__(self) -> str:
        return "RollAugmentation()"

"""Recentring on the midpoint m = (s + g)/2 only, no rotation (the paper's +12.3 split).

    Phi(p) = p - m;   the query enters as g - s (3 numbers), since s - m = -(g - s)/2.
Exactly translation-invariant; rotations of the world reach the network unchanged.
"""
from __future__ import annotations

import torch

from ..geometry.frames import transform_scene
from .base import Conditioning, Frame


class Translation(Frame):
    cond_dim = 3

    def points_to_frame(self, x, scene, start, goal):
        m = 0.5 * (start + goal)                                          # (B, 3)
        eye = torch.eye(3, dtype=m.dtype, device=m.device).expand(m.shape[0], 3, 3)
        scene_f = transform_scene(scene, eye, -m)
        x_f = None if x is None else x - m[:, None, :]
        return x_f, scene_f, Conditioning(goal - start)

    def vectors_from_frame(self, v_f, start, goal):
        return v_f

"""The world-level pose velocity field: pose frame in, network, frame out.

    (v, omega)(x_t, t | s, g, O) = R^T net(PoseFrame(x_t, O | s, g), t, cond)

x_t (B, 64, 7) world poses, t (B,), scene a torch Scene batched over B, start/goal (B, 7);
returns (B, 64, 6) world-frame (linear velocity, spatial angular velocity). The equivariance
it should have (Eq. field-equivariance for poses): for T = (Q, tau) acting on poses by
(p, M) -> (Q p + tau, Q M), f(T x, t, T P) = (Q v, Q omega).
"""
from __future__ import annotations

import torch
from torch import nn

from ..geometry.scene import Scene
from ..models.field import VelocityField
from .frames import PoseFrame, PoseFrameAveraging


class PoseVelocityField(VelocityField):
    """``VelocityField`` over poses: same frame-in / network / frame-out pipeline and checks,
    with 7-number waypoints and a pose frame."""

    state_dim = 7

    def __init__(self, frame: PoseFrame | PoseFrameAveraging, network: nn.Module):
        if not isinstance(frame, (PoseFrame, PoseFrameAveraging)):
            raise ValueError(f"PoseVelocityField needs a PoseFrame (or PoseFrameAveraging), got {type(frame).__name__}")
        super().__init__(frame, network)

    def scene_code(self, scene: Scene, start: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        _, scene_f, cond, _ = self.frame.to_frame(None, scene, start, goal)
        return self.network.encode(scene_f, cond)

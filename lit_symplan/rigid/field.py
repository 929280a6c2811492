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
from .frames import PoseFrame, PoseFrameAveraging


class PoseVelocityField(nn.Module):
    def __init__(self, frame: PoseFrame | PoseFrameAveraging, network: nn.Module):
        super().__init__()
        if not isinstance(frame, (PoseFrame, PoseFrameAveraging)):
            raise ValueError(f"PoseVelocityField needs a PoseFrame (or PoseFrameAveraging), got {type(frame).__name__}")
        if getattr(network, "cond_dim", frame.cond_dim) != frame.cond_dim:
            raise ValueError(f"network.cond_dim={network.cond_dim} but the pose frame supplies {frame.cond_dim} "
                             f"query numbers; set cond_dim: {frame.cond_dim}")
        enc = getattr(network, "encoder", None)
        if enc is not None and getattr(enc, "query_dim", 0) != frame.obstacle_query_dim:
            raise ValueError(f"encoder.query_dim={enc.query_dim} but the frame appends {frame.obstacle_query_dim}")
        self.frame, self.network = frame, network

    @staticmethod
    def _check(x_t, t, scene, start, goal):
        if x_t.dim() != 3 or x_t.shape[-1] != 7:
            raise ValueError(f"x_t must be (B, N, 7) world poses, got {tuple(x_t.shape)}")
        B = x_t.shape[0]
        if t.shape != (B,):
            raise ValueError(f"t must be (B,) = ({B},), got {tuple(t.shape)}")
        if start.shape != (B, 7) or goal.shape != (B, 7):
            raise ValueError(f"start/goal must be (B, 7) = ({B}, 7) poses, got {tuple(start.shape)} / {tuple(goal.shape)}")
        if not scene.is_torch or scene.batch_shape != (B,):
            raise ValueError(f"scene must be a torch Scene batched over B={B}, got batch shape {scene.batch_shape}")

    def forward(self, x_t: torch.Tensor, t: torch.Tensor, scene: Scene, start: torch.Tensor,
                goal: torch.Tensor) -> torch.Tensor:
        self._check(x_t, t, scene, start, goal)
        return self.frame.evaluate(self.network, x_t, t, scene, start, goal)

    def scene_code(self, scene: Scene, start: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        _, scene_f, cond, _ = self.frame.to_frame(None, scene, start, goal)
        return self.network.encode(scene_f, cond)

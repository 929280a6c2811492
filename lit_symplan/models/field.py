"""The world-level velocity field: frame in, network, frame out.

    v(x_t, t | s, g, O) = from_frame( network( to_frame(x_t, O | s, g), t, cond ) )

with frame averaging when the frame is a ``FrameAveraging``. The state space is the frame's
(``field.space``): x_t (B, 64, space.dim) world states in, (B, 64, space.tangent_dim) world
velocities out. Every equivariance test is written against ``VelocityField.forward`` (paper
Eq. field-equivariance: v(T x, t, T P) = R v(x, t, P), R on each 3-vector of v).
"""
from __future__ import annotations

import torch
from torch import nn

from ..frames.base import Frame
from ..geometry.scene import Scene
from .fused_tcn import fused_field, fused_field_reason


class VelocityField(nn.Module):
    def __init__(self, frame: Frame, network: nn.Module):
        super().__init__()
        if getattr(network, "cond_dim", frame.cond_dim) != frame.cond_dim:
            raise ValueError(f"network.cond_dim={network.cond_dim} but frame {type(frame).__name__} "
                             f"supplies {frame.cond_dim} query numbers; set cond_dim: {frame.cond_dim}")
        enc = getattr(network, "encoder", None)
        if enc is not None and getattr(enc, "query_dim", 0) != frame.obstacle_query_dim:
            raise ValueError(f"encoder.query_dim={enc.query_dim} but frame {type(frame).__name__} "
                             f"appends {frame.obstacle_query_dim} query numbers to each obstacle; "
                             f"set query_dim: {frame.obstacle_query_dim}")
        sp = frame.space
        for what, want, got in (("state_features", sp.feature_dim, getattr(network, "state_features", 3)),
                                ("velocity_dim", sp.tangent_dim, getattr(network, "velocity_dim", 3))):
            if got != want:
                raise ValueError(f"network.{what}={got} but frame {type(frame).__name__} on {sp!r} needs "
                                 f"{want}; set {what}: {want}")
        self.frame = frame
        self.network = network

    @property
    def space(self):
        """The state space the field acts on (its frame's)."""
        return self.frame.space

    def _check(self, x_t, t, scene, start, goal):
        D = self.space.dim
        if x_t.dim() != 3 or x_t.shape[-1] != D:
            raise ValueError(f"x_t must be (B, N, {D}) world waypoints, got {tuple(x_t.shape)}")
        B = x_t.shape[0]
        if t.shape != (B,):
            raise ValueError(f"t must be (B,) = ({B},), got {tuple(t.shape)}")
        if start.shape != (B, D) or goal.shape != (B, D):
            raise ValueError(f"start/goal must be (B, {D}) = ({B}, {D}), "
                             f"got {tuple(start.shape)} / {tuple(goal.shape)}")
        if not scene.is_torch or scene.batch_shape != (B,):
            raise ValueError(f"scene must be a torch Scene batched over B={B}, got batch shape "
                             f"{scene.batch_shape}")

    def forward(self, x_t: torch.Tensor, t: torch.Tensor, scene: Scene, start: torch.Tensor,
                goal: torch.Tensor) -> torch.Tensor:
        """x_t (B, 64, dim) world, t (B,), scene batched over B, start/goal (B, dim) -> world velocities."""
        self._check(x_t, t, scene, start, goal)
        if not fused_field_reason(self.frame, self.network, x_t, t):     # frame and network as kernels
            return fused_field(self.network, x_t, t, scene, start, goal)
        return self.frame.evaluate(self.network, x_t, t, scene, start, goal)

    def scene_code(self, scene: Scene, start: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        """The obstacle encoder's pooled code (B, 128) as the network sees it (one roll for FA)."""
        _, scene_f, cond = self.frame.to_frame(None, scene, start, goal)
        return self.network.encode(scene_f, cond)

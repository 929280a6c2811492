"""What every frame shares: the conditioning record and the evaluate pipeline.

A frame is a parameter-free map from the world task to what the network sees:

    to_frame(x, scene, s, g) -> (x_f, scene_f, cond)        x (B, 64, 3) world waypoints
    v = from_frame(v_f, s, g)                               v_f (B, 64, 3) frame velocities

and ``evaluate`` is frame in, network, frame out (paper Sec. 3.2: "the field is evaluated
entirely inside the frame ... returned to the world by the rotation alone").
Velocities are free vectors: they never pick up the frame's translation.
"""
from __future__ import annotations

import contextlib
from typing import NamedTuple, Optional

import torch
from torch import nn

from ..geometry.scene import Scene


class Conditioning(NamedTuple):
    """What a frame tells the network about the query, besides the frame itself.

    query: (B, cond_dim) numbers FiLM-ed into the trunk (world: (s, g), 6; translation:
        g - s, 3; reduced: l, 1).
    obstacle_query: (B, q) concatenated to every obstacle's features before the encoder's
        pool (query_conditioned only), or None.
    """
    query: torch.Tensor
    obstacle_query: Optional[torch.Tensor] = None


def full_precision(like: torch.Tensor):
    """A context in which autocast is off: frame maps stay in the inputs' float precision.

    Under bf16 autocast an einsum would round frame coordinates to about 3 significant digits
    (an error of 0.004 in [-1, 1], a seventh of the robot radius); the geometry must not."""
    if torch.is_autocast_enabled(like.device.type):
        return torch.autocast(device_type=like.device.type, enabled=False)
    return contextlib.nullcontext()


class Frame(nn.Module):
    """Base class: subclasses define ``to_frame`` / ``from_frame`` and the two dims below."""

    #: number of query numbers in ``Conditioning.query``
    cond_dim: int = 0
    #: number of query numbers appended to each obstacle (0: none)
    obstacle_query_dim: int = 0

    def to_frame(self, x: Optional[torch.Tensor], scene: Scene, start: torch.Tensor,
                 goal: torch.Tensor) -> tuple[Optional[torch.Tensor], Scene, Conditioning]:
        raise NotImplementedError

    def from_frame(self, v_f: torch.Tensor, start: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    def evaluate(self, network: nn.Module, x_t: torch.Tensor, t: torch.Tensor, scene: Scene,
                 start: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        """World field v(x_t, t | s, g, O) = from_frame(network(to_frame(x_t, ...)))."""
        with full_precision(x_t):
            x_f, scene_f, cond = self.to_frame(x_t, scene, start, goal)
        v_f = network(x_f, t, scene_f, cond)
        with full_precision(x_t):
            return self.from_frame(v_f.to(x_t.dtype), start, goal)

    def extra_repr(self) -> str:
        return f"cond_dim={self.cond_dim}, obstacle_query_dim={self.obstacle_query_dim}"

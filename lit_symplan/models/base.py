"""The network protocol: what ``VelocityField`` needs of the network behind a frame.

    net(x_f, t, scene_f, cond) -> v_f
        x_f (B, N, state_features) frame features (``space.feature_dim``), t (B,), scene_f the
        frame's scene batched over B, cond a ``frames.Conditioning`` -> v_f (B, N, velocity_dim)
        frame velocities (``space.tangent_dim``), each 3-vector a free vector.
    net.cond_dim        the length of ``cond.query`` it reads (linked from the frame in YAML)
    net.encode(scene_f, cond) -> (B, code) the pooled obstacle code; sampling caches it once per
        call (``lit_symplan.scene_memo``), so the trunk must not read the obstacles any other way.
    net.encoder.query_dim   numbers appended to each obstacle (``frame.obstacle_query_dim``)
    net.state_features, net.velocity_dim   optional, 3 when absent (a point-mass-only network)

``VelocityField`` checks each of these against its frame at construction, with a one-line
error naming the setting to change.
"""
from __future__ import annotations

from typing import Protocol

import torch

from ..frames.base import Conditioning
from ..geometry.scene import Scene


class PlannerNetwork(Protocol):
    cond_dim: int

    def __call__(self, x_f: torch.Tensor, t: torch.Tensor, scene_f: Scene,
                 cond: Conditioning) -> torch.Tensor: ...

    def encode(self, scene_f: Scene, cond: Conditioning) -> torch.Tensor: ...

"""The Objective protocol: what a ``PlannerModule`` needs of a generative objective.

jsonargparse resolves a ``class_path`` against this Protocol, so any class with these methods
plugs in (``FlowMatching``, ``DDPM``, a user's own objective) without a registry. Parameters
are left unannotated on purpose: jsonargparse then accepts any annotation in the
implementation.

The contract, on the field's state space (``field.space``, or the ``space`` passed in):

    loss(field, batch, generator=None, space=None) -> scalar tensor
        batch as ``ExpertDataModule`` makes it: paths (B, 64, dim), start/goal (B, dim) (the
        paths' own ends), scene batched over B. Interior waypoints only: the ends are pinned.
    sample(field, scene, start, goal, steps=None, generator=None, x0=None, space=None)
        -> (B, 64, dim) world trajectories on the space, x[:, 0] == start, x[:, -1] == goal
        exactly. ``field`` may be any callable (x_t, t, scene, start, goal) -> velocities.

An objective draws its randomness from ``generator`` (or the global RNG) on the CPU, so
a seed gives the same samples on every device. An objective that works on some spaces only
refuses the others with a ValueError naming the space (``DDPM``: Euclidean3 only).
"""
from __future__ import annotations

from typing import Protocol

import torch


def one_time(value: float, rows: int, like: torch.Tensor) -> torch.Tensor:
    """The flow time of one integration step for every row: (rows,), a broadcast view of one
    number (stride 0), which tells the trunk that all rows share it so that it embeds it once
    (``models.tcn.block_modulation``); any other consumer sees an ordinary (rows,) tensor."""
    return torch.full((1,), value, dtype=like.dtype, device=like.device).expand(rows)


class Objective(Protocol):
    def loss(self, field, batch): ...

    def sample(self, field, scene, start, goal, steps=None, generator=None): ...

"""Structural types for the parts a ``PlannerModule`` is assembled from (chosen by class_path).

jsonargparse resolves a ``class_path`` against these Protocols, so any class with these
methods plugs in (``FlowMatching``, ``DDPM``, a user's own objective) without a registry.
Parameters are left unannotated on purpose: jsonargparse then accepts any annotation in the
implementation.
"""
from __future__ import annotations

from typing import Protocol


class Objective(Protocol):
    """A generative objective: a training loss and a sampler over a world-frame velocity field.

    loss(field, batch) -> scalar; batch as produced by ``ExpertDataModule`` (paths (B,64,3),
    start/goal (B,3), scene batched over B).
    sample(field, scene, start, goal, steps, generator) -> (B,64,3) world trajectories with
    x[:,0] == start and x[:,-1] == goal.
    """

    def loss(self, field, batch): ...

    def sample(self, field, scene, start, goal, steps=None, generator=None): ...

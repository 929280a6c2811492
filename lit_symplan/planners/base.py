"""The one interface every classical planner implements.

    planner.plan(scene, start, goal, rng) -> PlanResult

A result either holds a (64, 3) world-frame path with path[0] == start, path[-1] == goal, or
reports failure with a reason (``path`` may still hold the planner's best attempt, e.g. CHOMP's
colliding output, so evaluation can record what it produced). ``success`` means the planner
claims a solution; evaluation always re-runs the dense collision check itself.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from ..geometry.scene import Scene


@dataclass
class PlanResult:
    path: np.ndarray | None          # (N_WAYPOINTS, 3) or None when nothing was produced
    success: bool
    reason: str = ""                 # why it failed ("timeout", "start in collision", ...)
    seconds: float = 0.0             # wall time of this plan() call
    info: dict = field(default_factory=dict)


@runtime_checkable
class ClassicalPlanner(Protocol):
    name: str

    def plan(self, scene: Scene, start: np.ndarray, goal: np.ndarray,
             rng: np.random.Generator) -> PlanResult: ...

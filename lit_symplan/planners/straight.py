"""The floor: join start to goal with a straight segment of 64 evenly spaced waypoints."""
from __future__ import annotations

import time

import numpy as np

from ..constants import N_WAYPOINTS, ROBOT_RADIUS
from ..geometry.scene import Scene
from .base import PlanResult
from .common import as_arrays, check_endpoints, endpoint_failure, straight_line


class StraightLine:
    """Always returns the straight path; success iff it passes the dense collision check. An end
    the robot's sphere cannot occupy is reported as such ("start in collision"), like every planner."""

    name = "straight"

    def __init__(self, rho: float = ROBOT_RADIUS):
        self.rho = rho

    def plan(self, scene: Scene, start, goal, rng: np.random.Generator | None = None) -> PlanResult:
        t0 = time.perf_counter()
        start, goal = check_endpoints(start, goal)
        path = straight_line(start, goal, N_WAYPOINTS)
        arr = as_arrays(scene)
        clr = arr.clearance(path, rho=self.rho)
        ok = clr >= 0
        why = "" if ok else (endpoint_failure(arr, start, goal, self.rho) or "straight line collides")
        return PlanResult(path, ok, why, time.perf_counter() - t0,
                          {"clearance": clr})

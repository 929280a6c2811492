"""The floor: join start to goal by the state space's geodesic, 64 evenly spaced waypoints (the
point mass's straight line; a pose's position line and rotation geodesic)."""
from __future__ import annotations

import time

import numpy as np
import torch

from ..constants import N_WAYPOINTS, ROBOT_RADIUS
from ..geometry.scene import Scene
from ..geometry.spaces import Euclidean3, StateSpace
from .base import PlanResult
from .common import as_arrays, endpoint_failure


class StraightLine:
    """Always returns the geodesic path (64, dim); success iff it passes the space's dense check.
    Named by the space's ``floor_name`` ("straight", "geodesic"). An end the robot cannot occupy
    is reported as such ("start in collision"), like every planner."""

    def __init__(self, rho: float = ROBOT_RADIUS, space: StateSpace = Euclidean3()):
        self.rho, self.space, self.name = rho, space, space.floor_name

    def plan(self, scene: Scene, start, goal, rng: np.random.Generator | None = None) -> PlanResult:
        """start, goal (dim,) -> PlanResult with the geodesic (64, dim), float64."""
        t0 = time.perf_counter()
        ends = []
        for name, v in (("start", start), ("goal", goal)):
            a = np.asarray(v, dtype=np.float64)
            if a.shape != (self.space.dim,):
                raise ValueError(f"{name} must have shape ({self.space.dim},), got {a.shape}")
            self.space.check(name, a)
            ends.append(torch.as_tensor(a)[None])
        path = self.space.geodesic(*ends, N_WAYPOINTS)[0].numpy()
        clr = float(self.space.clearance(path[None], np.zeros(1, np.int64), Scene.stack([scene.to_numpy()]),
                                         rho=self.rho)[0])
        ok = clr >= 0
        why = "" if ok else (self._end_failure(scene, *ends) or f"{self.name} path collides")
        return PlanResult(path, ok, why, time.perf_counter() - t0,
                          {"clearance": clr})

    def _end_failure(self, scene: Scene, start, goal) -> str:
        """'' when the robot fits at both ends, else "start in collision" / "goal in collision"."""
        if self.space.name == "r3":
            return endpoint_failure(as_arrays(scene), start[0].numpy(), goal[0].numpy(), self.rho)
        for name, x in (("start", start), ("goal", goal)):
            try:
                self.space.check_endpoints_free(scene, x.numpy(), x.numpy())
            except ValueError:
                return f"{name} in collision"
        return ""

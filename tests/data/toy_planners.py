"""Cheap deterministic planners for the generation tests (the real expert is slow and lands separately).

All implement ``plan(scene, start, goal, rng) -> PlanResult``; their results depend only on
their arguments, so generation with them must be exactly reproducible.
"""
from __future__ import annotations

import numpy as np

from lit_symplan.constants import N_WAYPOINTS
from lit_symplan.planners.base import PlanResult


def polyline(points: np.ndarray, n: int = N_WAYPOINTS) -> np.ndarray:
    """(K, 3) corner points -> (n, 3) waypoints uniform in arc length, ends exact."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.linspace(0.0, s[-1], n)
    out = np.stack([np.interp(t, s, points[:, k]) for k in range(3)], axis=1)
    out[0], out[-1] = points[0], points[-1]
    return out


class StraightLine:
    """Claims success for the straight segment; the generator's dense check must reject collisions."""
    name = "toy_straight"

    def plan(self, scene, start, goal, rng):
        return PlanResult(polyline(np.stack([start, goal])), True)


class RandomDetour:
    """Through one random midpoint; with probability fail_prob reports a timeout instead."""
    name = "toy_detour"

    def __init__(self, scale: float = 0.5, fail_prob: float = 0.2):
        self.scale, self.fail_prob = scale, fail_prob

    def plan(self, scene, start, goal, rng):
        if rng.random() < self.fail_prob:
            return PlanResult(None, False, "timeout: toy")
        mid = (start + goal) / 2 + self.scale * rng.normal(size=3)
        return PlanResult(polyline(np.stack([start, mid, goal])), True)


class ManyDetour(RandomDetour):
    """RandomDetour with a batched plan_many entry point (the generator must prefer it)."""
    name = "toy_many"

    def plan_many(self, scene, start, goal, n, rng):
        return [self.plan(scene, start, goal, rng) for _ in range(n)]


class Raising:
    """Every call raises: a broken planner, which must stop generation with a clear error."""
    name = "toy_raising"

    def plan(self, scene, start, goal, rng):
        raise ZeroDivisionError("toy planner is broken")


class Sometimes:
    """Raises on some runs (counted as 'exception' failures) and returns wrong endpoints on others."""
    name = "toy_sometimes"

    def plan(self, scene, start, goal, rng):
        u = rng.random()
        if u < 0.2:
            raise RuntimeError("flaky")
        if u < 0.4:
            return PlanResult(polyline(np.stack([start, goal + 0.1])), True)
        mid = (start + goal) / 2 + 0.5 * rng.normal(size=3)
        return PlanResult(polyline(np.stack([start, mid, goal])), True)


class SlowDetour(RandomDetour):
    """RandomDetour that sleeps TOY_SLEEP seconds per run (read from the environment, so the
    sleep is not part of the config hash): lets a test kill a generation run mid-way."""
    name = "toy_slow"

    def plan(self, scene, start, goal, rng):
        import os
        import time
        time.sleep(float(os.environ.get("TOY_SLEEP", "0")))
        return super().plan(scene, start, goal, rng)


class GlobalRngDetour(RandomDetour):
    """Ignores the generator it is given and draws from numpy's global state: the negative control
    for per-pair seeding (its output depends on how much was drawn before, e.g. across a resume)."""
    name = "toy_global_rng"

    def plan(self, scene, start, goal, rng):
        return super().plan(scene, start, goal, np.random.mtrand._rand)

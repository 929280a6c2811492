"""Tiny planner-like objects and hand-built scenes for the eval tests (no trained model needed)."""
from __future__ import annotations

import numpy as np
import torch
from run_fakes import straight_batches  # noqa: F401  (shared with the other test folders)

from lit_symplan.geometry.scene import Scene
from lit_symplan.planners.base import PlanResult


def wall_scene(half_x: float = 0.05) -> Scene:
    """One thin box wall at x = 0 spanning y, z in [-0.5, 0.5]; no spheres."""
    return Scene(np.zeros((0, 3)), np.zeros(0), np.zeros((1, 3)), np.array([[half_x, 0.5, 0.5]]),
                 np.eye(3)[None])


def jump_path(x_gap: float = 0.2) -> np.ndarray:
    """64 waypoints, 32 left of the wall and 32 right of it: every waypoint is free, but the
    segment between waypoints 31 and 32 crosses the wall."""
    left = np.linspace([-0.9, 0.0, 0.0], [-x_gap, 0.0, 0.0], 32)
    right = np.linspace([x_gap, 0.0, 0.0], [0.9, 0.0, 0.0], 32)
    return np.concatenate([left, right])


def around_path() -> np.ndarray:
    """Same endpoints as jump_path, going over the wall (z up to 0.7): free."""
    t = np.linspace(0, 1, 64)
    x = -0.9 + 1.8 * t
    z = 0.7 * np.sin(np.pi * t)
    return np.stack([x, np.zeros_like(t), z], -1)


class FixedSampler:
    """sample_batch returning, per query, the given (K, 64, 3) paths (shifted to the endpoints)."""

    name = "fixed"

    def __init__(self, paths: np.ndarray):
        self.paths = torch.as_tensor(paths, dtype=torch.float64)

    def sample_batch(self, scenes, start, goal, num_samples=1, steps=0, generator=None):
        Q = start.shape[0]
        return self.paths[None, :num_samples].expand(Q, -1, -1, -1).clone()


class StraightPlanner:
    """A classical-planner-shaped straight line (success claimed), for protocol tests."""

    name = "straight"

    def plan(self, scene, start, goal, rng):
        return PlanResult(np.linspace(start, goal, 64), True, "", 0.0)


class FailingPlanner:
    """Reports failure without a path on every query."""

    name = "failing"

    def plan(self, scene, start, goal, rng):
        return PlanResult(None, False, "timeout", 0.0)


def tiny_module():
    from lit_symplan.lightning.config import build_module, model_config_from_files
    return build_module(model_config_from_files(["configs/scale/tiny.yaml"]))


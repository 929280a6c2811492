"""The hybrid repairs from the samples that collide least: CHOMP is warm-started from the
``repair_from`` samples of highest reference clearance (shallowest penetration), in that order."""
import numpy as np
import pytest
import torch

from lit_symplan.geometry import Scene, path_clearance
from lit_symplan.planners import CHOMP, Hybrid, PlanResult
from lit_symplan.planners.chomp import CHOMPResult

R = 0.2
START, GOAL = np.array([-0.6, 0.5, 0.0]), np.array([0.6, 0.5, 0.0])
BUMPS = (0.5, 0.3, 0.4, 0.29, 0.35, 0.45)       # each dips towards the sphere by this much


def one_sphere() -> Scene:
    return Scene(np.zeros((1, 3)), np.array([R]), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3, 3)))


def bowed_paths() -> np.ndarray:
    """(len(BUMPS), 64, 3): start to goal, bowed towards the sphere; every one collides."""
    tau = np.linspace(0, 1, 64)[:, None]
    line = START + tau * (GOAL - START)
    return np.stack([line - a * np.sin(np.pi * tau) * np.array([0.0, 1.0, 0.0]) for a in BUMPS])


class FixedSampler:
    def sample(self, scene, start, goal, num_samples, steps, generator=None, **kw):
        return torch.as_tensor(bowed_paths()[:num_samples])


class RecordingRepair(CHOMP):
    """A repair that only records where it was warm-started, and never succeeds."""

    def __init__(self):
        super().__init__()
        self.starts = []

    def optimize(self, path, arr, *args, **kw):
        self.starts.append(np.array(path, np.float64))
        return CHOMPResult(np.array(path, np.float64), False, 0, np.zeros(1))


class FailingFallback:
    name = "failing"

    def plan(self, scene, start, goal, rng):
        return PlanResult(None, False, "no fallback in this test")


def _order(repair_from):
    repair = RecordingRepair()
    h = Hybrid(FixedSampler(), samples=len(BUMPS), repair_from=repair_from, repair=repair,
               fallback=FailingFallback())
    res = h.plan(one_sphere(), START, GOAL, np.random.default_rng(0))
    paths = bowed_paths()
    same = [[np.allclose(s, p, atol=1e-12, rtol=0) for p in paths] for s in repair.starts]
    got = [int(np.flatnonzero(row)[0]) for row in same]
    return res, got


@pytest.mark.parametrize("repair_from", [1, 3, len(BUMPS)])
def test_repair_starts_from_the_least_collision(repair_from):
    clr = path_clearance(bowed_paths(), one_sphere())                 # the reference, torch
    assert np.all(clr < 0) and len(set(np.round(clr, 6))) == len(BUMPS)
    res, got = _order(repair_from)
    assert got == list(np.argsort(-clr)[:repair_from])               # shallowest first
    assert not res.success and res.info["repairs"] == repair_from


def test_negative_control_deepest_first_is_another_order():
    clr = path_clearance(bowed_paths(), one_sphere())
    assert list(np.argsort(clr)[:3]) != list(np.argsort(-clr)[:3])

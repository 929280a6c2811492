"""Start-goal pose problems for the L-body on the PointMass3D scenes.

Positions are drawn exactly as for the point mass (uniform in [-0.95, 0.95]^3, |g - s| >= 1.0,
``lit_symplan.benchmark.problems`` constants); orientations are Haar-uniform. A pose is kept
only if all five spheres are free (min_j sdf(c_j) >= rho) at start and goal. Held-out rigid
problems use envs 250..299 x 10 pairs (500) like the point-mass set, from their own random
streams, so they are reproducible and never coincide with a training pair.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .problems import MIN_SEPARATION, SAMPLE_BOUND
from .scenes import DEFAULT_SEED, env_rng, make_scene
from ..constants import HELDOUT_ENVS, HELDOUT_PAIRS, ROBOT_RADIUS
from ..geometry.scene import Scene
from ..geometry.pose_collision import body_clearance
from ..geometry.so3 import random_quaternion_np

_RIGID_HELDOUT_STREAM = 29
_RIGID_TRAIN_STREAM = 41
_MAX_TRIES = 5000
_BLOCK = 64                    # candidates drawn per rejection round


@dataclass(frozen=True)
class RigidProblem:
    env_index: int
    start: np.ndarray     # (7,) pose (x, y, z, qw, qx, qy, qz)
    goal: np.ndarray      # (7,)
    pair_index: int = 0

    def __repr__(self) -> str:
        return (f"RigidProblem(env={self.env_index}, pair={self.pair_index}, "
                f"start={np.round(self.start, 3)}, goal={np.round(self.goal, 3)})")


def sample_free_poses(scene: Scene, n: int, rng: np.random.Generator, rho: float = ROBOT_RADIUS,
                      bound: float = SAMPLE_BOUND) -> np.ndarray:
    """n poses (n, 7) with the whole body free, positions uniform in [-bound, bound]^3."""
    out = []
    tries = 0
    while len(out) < n:
        tries += 1
        if tries > _MAX_TRIES:
            raise ValueError(f"could not sample {n} free body poses (scene too cluttered?)")
        cand = np.concatenate([rng.uniform(-bound, bound, size=(_BLOCK, 3)), random_quaternion_np(rng, _BLOCK)], 1)
        ok = body_clearance(cand, scene, rho) >= 0
        out.extend(cand[ok])
    return np.array(out[:n]).reshape(n, 7)


def sample_pose_pairs(scene: Scene, n_pairs: int, rng: np.random.Generator, rho: float = ROBOT_RADIUS,
                      min_separation: float = MIN_SEPARATION, bound: float = SAMPLE_BOUND):
    """n_pairs free (start, goal) poses with |p_g - p_s| >= min_separation -> (n,7), (n,7)."""
    if n_pairs < 0:
        raise ValueError(f"n_pairs must be >= 0, got {n_pairs}")
    starts, goals = [], []
    tries = 0
    while len(starts) < n_pairs:
        tries += 1
        if tries > _MAX_TRIES * max(n_pairs, 1):
            raise ValueError(f"could not sample {n_pairs} free start-goal pose pairs")
        s, g = sample_free_poses(scene, 2, rng, rho, bound)
        if np.linalg.norm(g[:3] - s[:3]) < min_separation:
            continue
        starts.append(s); goals.append(g)
    return np.array(starts).reshape(-1, 7), np.array(goals).reshape(-1, 7)


def rigid_env_problems(env_index: int, n_pairs: int, stream: int = _RIGID_HELDOUT_STREAM,
                       seed: int = DEFAULT_SEED, scene: Scene | None = None, **scene_kw) -> list[RigidProblem]:
    scene = make_scene(env_index, seed=seed, **scene_kw) if scene is None else scene
    s, g = sample_pose_pairs(scene, n_pairs, env_rng(env_index, seed, stream))
    return [RigidProblem(env_index, s[i], g[i], i) for i in range(n_pairs)]


def rigid_heldout_problems(envs=HELDOUT_ENVS, pairs: int = HELDOUT_PAIRS, seed: int = DEFAULT_SEED,
                           **scene_kw) -> list[RigidProblem]:
    """The held-out rigid problems: by default envs 250..299 x 10 pairs = 500."""
    out: list[RigidProblem] = []
    for e in envs:
        out.extend(rigid_env_problems(int(e), pairs, _RIGID_HELDOUT_STREAM, seed, **scene_kw))
    return out


def rigid_training_pairs(env_index: int, n_pairs: int, seed: int = DEFAULT_SEED,
                         scene: Scene | None = None, **scene_kw):
    """Training pose pairs of one environment -> (start (P,7), goal (P,7))."""
    scene = make_scene(env_index, seed=seed, **scene_kw) if scene is None else scene
    return sample_pose_pairs(scene, n_pairs, env_rng(env_index, seed, _RIGID_TRAIN_STREAM))

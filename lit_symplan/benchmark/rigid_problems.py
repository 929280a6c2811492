"""Start-goal pose problems for the L-body on the PointMass3D scenes.

Positions are drawn exactly as for the point mass (uniform in [-0.95, 0.95]^3, |g - s| >= 1.0,
``lit_symplan.benchmark.problems`` constants); orientations are Haar-uniform. A pose is kept
only if all five spheres are free (min_j sdf(c_j) >= rho) at start and goal. Held-out rigid
problems use envs 250..299 x 10 pairs (500) like the point-mass set, from their own random
streams, so they are reproducible and never coincide with a training pair. ``offsets`` is the
body (``geometry.body``; the calibration sweep passes other L's), default the calibrated one.
"""
from __future__ import annotations

import functools

import numpy as np

from ..constants import HELDOUT_ENVS, HELDOUT_PAIRS, ROBOT_RADIUS
from ..geometry.body import L_BODY_OFFSETS
from ..geometry.pose_collision import body_clearance
from ..geometry.scene import Scene
from ..geometry.so3 import random_quaternion_np
from .problems import MIN_SEPARATION, SAMPLE_BOUND, PairStreams, Problem, rejection_pairs
from .scenes import DEFAULT_SEED

_RIGID_HELDOUT_STREAM = 29
_RIGID_TRAIN_STREAM = 41
_MAX_TRIES = 5000
_BLOCK = 64                    # candidates drawn per rejection round


RigidProblem = Problem        # start / goal (7,) poses (x, y, z, qw, qx, qy, qz)


def sample_free_poses(scene: Scene, n: int, rng: np.random.Generator, rho: float = ROBOT_RADIUS,
                      bound: float = SAMPLE_BOUND, offsets=L_BODY_OFFSETS) -> np.ndarray:
    """n poses (n, 7) with the whole body free, positions uniform in [-bound, bound]^3."""
    out = []
    tries = 0
    while len(out) < n:
        tries += 1
        if tries > _MAX_TRIES:
            raise ValueError(f"could not sample {n} free body poses (scene too cluttered?)")
        cand = np.concatenate([rng.uniform(-bound, bound, size=(_BLOCK, 3)),
                               random_quaternion_np(rng, _BLOCK)], 1)
        ok = body_clearance(cand, scene, rho, offsets) >= 0
        out.extend(cand[ok])
    return np.array(out[:n]).reshape(n, 7)


def sample_pose_pairs(scene: Scene, n_pairs: int, rng: np.random.Generator, rho: float = ROBOT_RADIUS,
                      min_separation: float = MIN_SEPARATION, bound: float = SAMPLE_BOUND,
                      offsets=L_BODY_OFFSETS):
    """n_pairs free (start, goal) poses with |p_g - p_s| >= min_separation -> (n,7), (n,7)."""
    return rejection_pairs(n_pairs, lambda: sample_free_poses(scene, 2, rng, rho, bound, offsets),
                           lambda s, g: True,
                           min_separation, _MAX_TRIES)


POSE_PAIRS = PairStreams(sample_pose_pairs, _RIGID_HELDOUT_STREAM, _RIGID_TRAIN_STREAM)


def rigid_heldout_problems(envs=HELDOUT_ENVS, pairs: int = HELDOUT_PAIRS, seed: int = DEFAULT_SEED,
                           offsets=L_BODY_OFFSETS, **scene_kw) -> list[Problem]:
    """The held-out rigid problems for the body ``offsets`` (5, 3): by default envs 250..299 x 10
    pairs = 500 (another body: the calibration sweep of ``benchmarks/rigid_body_floor.py``)."""
    streams = POSE_PAIRS if offsets is L_BODY_OFFSETS else PairStreams(
        functools.partial(sample_pose_pairs, offsets=offsets), _RIGID_HELDOUT_STREAM, _RIGID_TRAIN_STREAM)
    return streams.heldout_problems(envs, pairs, seed, **scene_kw)


def rigid_training_pairs(env_index: int, n_pairs: int, seed: int = DEFAULT_SEED,
                         scene: Scene | None = None, **scene_kw):
    """Training pose pairs of one environment -> (start (P,7), goal (P,7))."""
    return POSE_PAIRS.training_pairs(env_index, n_pairs, seed, scene, **scene_kw)

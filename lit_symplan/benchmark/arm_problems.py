"""Start-goal problems for the Panda on the PandaTabletop scenes.

A configuration is drawn uniformly inside the joint limits and kept when the arm there is
free (``configuration_clearance >= 0``: the cover clears the scene and itself); a pair is kept
when its ends are at least ``MIN_JOINT_SEPARATION`` apart in joint space (Euclidean, rad).
Environments split as for the point mass: training 0..249, held out 250..299 x 10 pairs (500),
each set from its own random stream (the shared ``problems.heldout_problems`` /
``training_pairs`` machinery with the tabletop scenes).
"""
from __future__ import annotations

import numpy as np

from ..constants import HELDOUT_ENVS, HELDOUT_PAIRS
from ..geometry.arm_collision import configuration_clearance
from ..geometry.panda import N_JOINTS, panda
from ..geometry.scene import Scene
from .problems import Problem, heldout_problems, rejection_pairs, training_pairs
from .scenes import DEFAULT_SEED
from .tabletop import make_tabletop_scene

MIN_JOINT_SEPARATION = 1.0     # rad, |q_goal - q_start|
_ARM_HELDOUT_STREAM = 59
_ARM_TRAIN_STREAM = 61
_MAX_TRIES = 5000
_BLOCK = 64                    # candidates drawn per rejection round


def sample_free_configurations(scene: Scene, n: int, rng: np.random.Generator) -> np.ndarray:
    """n free configurations (n, 7), uniform inside the joint limits."""
    m = panda()
    out, tries = [], 0
    while len(out) < n:
        tries += 1
        if tries > _MAX_TRIES:
            raise ValueError(f"could not sample {n} free Panda configurations (scene too cluttered?)")
        cand = rng.uniform(m.lower, m.upper, size=(_BLOCK, N_JOINTS))
        out.extend(cand[configuration_clearance(cand, scene) >= 0])
    return np.array(out[:n]).reshape(n, N_JOINTS)


def sample_configuration_pairs(scene: Scene, n_pairs: int, rng: np.random.Generator,
                               min_separation: float = MIN_JOINT_SEPARATION):
    """n_pairs free (start, goal) configurations at least min_separation apart -> (n, 7), (n, 7)."""
    def far(s, g):
        return float(np.linalg.norm(g - s)) >= min_separation
    return rejection_pairs(n_pairs, lambda: sample_free_configurations(scene, 2, rng), far, 0.0, _MAX_TRIES)


def arm_heldout_problems(envs=HELDOUT_ENVS, pairs: int = HELDOUT_PAIRS, seed: int = DEFAULT_SEED,
                         **scene_kw) -> list[Problem]:
    """The held-out arm problems: by default envs 250..299 x 10 pairs = 500 (start/goal (7,))."""
    return heldout_problems(envs, pairs, seed, _ARM_HELDOUT_STREAM, sample_configuration_pairs,
                            scene_maker=make_tabletop_scene, **scene_kw)


def arm_training_pairs(env_index: int, n_pairs: int, seed: int = DEFAULT_SEED, scene: Scene | None = None,
                       **scene_kw):
    """Training configuration pairs of one environment -> (start (P, 7), goal (P, 7))."""
    return training_pairs(env_index, n_pairs, seed, scene, _ARM_TRAIN_STREAM, sample_configuration_pairs,
                          scene_maker=make_tabletop_scene, **scene_kw)

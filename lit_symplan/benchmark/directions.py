"""Training pairs with few start-goal directions per environment (a data preset, not the benchmark).

The benchmark's pairs point every way, so a model trained on them sees each scene from many
query directions: implicit roll diversity for the reduced frame. These pairs take that away:
environment e draws ``directions`` unit axes d_1..d_k (its own random stream), and pair p lies
along d_(p mod k): g = s + L d with the sign of d drawn, so each pair's g - s is parallel to
one of the k axes. s is uniform in [-SAMPLE_BOUND, SAMPLE_BOUND]^3, L uniform in
[MIN_SEPARATION, the cube's diagonal], kept when g is inside the cube and both ends are free
for the robot, as the benchmark's pairs are. Held-out problems are never drawn this way.
"""
from __future__ import annotations

import numpy as np

from ..constants import ROBOT_RADIUS
from ..geometry.compiled import scene_arrays, sdf_point
from ..geometry.scene import Scene
from .problems import _MAX_TRIES, MIN_SEPARATION, SAMPLE_BOUND, rejection_pairs
from .scenes import env_rng

_DIRECTION_STREAM = 41


def env_directions(env_index: int, directions: int, seed: int) -> np.ndarray:
    """Environment ``env_index``'s ``directions`` unit axes (k, 3), uniform on the sphere."""
    if int(directions) != directions or directions < 1:
        raise ValueError(f"directions must be a positive integer, got {directions!r}")
    d = env_rng(env_index, seed, _DIRECTION_STREAM).standard_normal((int(directions), 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def sample_pairs_along(scene: Scene, n_pairs: int, rng: np.random.Generator, axes: np.ndarray,
                       rho: float = ROBOT_RADIUS, min_separation: float = MIN_SEPARATION,
                       bound: float = SAMPLE_BOUND):
    """n_pairs free (start, goal), pair p along axes[p mod k] -> (n_pairs, 3), (n_pairs, 3)."""
    axes = np.asarray(axes, dtype=np.float64).reshape(-1, 3)
    arrs = scene_arrays(scene)
    ns, nbx = arrs[1].shape[0], arrs[3].shape[0]
    longest = 2 * bound * np.sqrt(3)
    count = [0]

    def draw():
        d = axes[count[0] % len(axes)] * rng.choice((-1.0, 1.0))
        s = rng.uniform(-bound, bound, size=3)
        g = s + rng.uniform(min_separation, longest) * d
        return s, g

    def free(s, g):
        ok = bool(np.all(np.abs(g) <= bound)) and min(sdf_point(s[0], s[1], s[2], *arrs, ns, nbx),
                                                      sdf_point(g[0], g[1], g[2], *arrs, ns, nbx)) >= rho
        count[0] += ok                       # the next pair takes the next axis
        return ok

    return rejection_pairs(n_pairs, draw, free, min_separation, _MAX_TRIES)


def few_direction_pairs(env_index: int, n_pairs: int, seed: int, scene: Scene, directions: int,
                        stream: int):
    """Environment ``env_index``'s training pairs along its ``directions`` axes (random ``stream``)."""
    axes = env_directions(env_index, directions, seed)
    return sample_pairs_along(scene, n_pairs, env_rng(env_index, seed, stream), axes)

"""PointMass3D: deterministic cluttered scenes, one per environment index.

The paper fixes 20 spheres + 20 oriented boxes in [-1,1]^3 and rho = 0.03 but not the
obstacle sizes. We pick the size distribution so that the straight segment joining a
held-out start-goal pair is collision-free on ~15.6% of the 500 held-out problems, the
paper's calibration anchor (measured value in BENCHMARKS.md / README). Sizes:
    sphere radius       ~ U[SPHERE_RADIUS_RANGE] * size_scale
    box half extents    ~ U[BOX_HALF_EXTENT_RANGE] * size_scale (each axis independently)
    centres             ~ U[-CENTER_BOUND, CENTER_BOUND]^3
    box rotations       ~ Haar-uniform on SO(3) (normalised Gaussian quaternion)
Each environment draws from its own numpy stream seeded by (seed, env_index, stream id), so
scenes are identical across processes and machines and independent of one another.
"""
from __future__ import annotations

import numpy as np

from ..constants import N_BOXES, N_SPHERES
from ..geometry.scene import Scene

GENERATOR_VERSION = "pointmass3d-v1"
SPHERE_RADIUS_RANGE = (0.16, 0.34)
BOX_HALF_EXTENT_RANGE = (0.10, 0.34)
CENTER_BOUND = 0.9
DEFAULT_SEED = 0
_SCENE_STREAM = 11     # stream ids keep scene, held-out pair and training pair draws disjoint


def env_rng(env_index: int, seed: int, stream: int) -> np.random.Generator:
    if env_index < 0:
        raise ValueError(f"env_index must be >= 0, got {env_index}")
    return np.random.default_rng([int(seed), int(env_index), int(stream)])


def quat_to_matrix_np(q: np.ndarray) -> np.ndarray:
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def make_scene(env_index: int, n_spheres: int = N_SPHERES, n_boxes: int = N_BOXES, seed: int = DEFAULT_SEED,
               size_scale: float = 1.0) -> Scene:
    """The PointMass3D scene of environment ``env_index`` (numpy float64, world frame)."""
    if n_spheres < 0 or n_boxes < 0:
        raise ValueError(f"obstacle counts must be >= 0, got n_spheres={n_spheres}, n_boxes={n_boxes}")
    if size_scale <= 0:
        raise ValueError(f"size_scale must be positive, got {size_scale}")
    rng = env_rng(env_index, seed, _SCENE_STREAM)
    sc = rng.uniform(-CENTER_BOUND, CENTER_BOUND, size=(n_spheres, 3))
    sr = rng.uniform(*SPHERE_RADIUS_RANGE, size=n_spheres) * size_scale
    bc = rng.uniform(-CENTER_BOUND, CENTER_BOUND, size=(n_boxes, 3))
    bh = rng.uniform(*BOX_HALF_EXTENT_RANGE, size=(n_boxes, 3)) * size_scale
    br = quat_to_matrix_np(rng.normal(size=(n_boxes, 4))) if n_boxes else np.zeros((0, 3, 3))
    return Scene(sc, sr, bc, bh, br)


def make_scenes(env_indices, **kw) -> Scene:
    """A padded batch of scenes for several environments."""
    return Scene.stack([make_scene(int(e), **kw) for e in env_indices])


def clutter_counts(n_obstacles: int) -> tuple[int, int]:
    """Split a clutter density into (spheres, boxes), half each as in the paper's 20 + 20."""
    if n_obstacles < 0:
        raise ValueError(f"n_obstacles must be >= 0, got {n_obstacles}")
    return n_obstacles - n_obstacles // 2, n_obstacles // 2

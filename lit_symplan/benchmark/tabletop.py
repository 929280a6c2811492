"""PandaTabletop: deterministic tabletop clutter in the Panda's reach, one scene per environment.

The Panda's base stands at the origin on a table, the box of half extents ``TABLE_HALF``
whose top face is the plane z = 0 (always box 0 of the scene). On it, per environment:

    spheres   radius ~ U[SPHERE_RADIUS_RANGE] * size_scale, centre at height ~ U[HEIGHT_RANGE]
    boxes     half extents ~ U[BOX_HALF_RANGE] * size_scale, resting on the table (centre
              height = half height), turned about z by a uniform yaw

with centres at a horizontal distance ~ U[REACH_RANGE] from the base axis and a uniform
azimuth; an obstacle is redrawn while it comes closer than ``BASE_KEEPOUT`` to the base axis
(the fixed base and the first link's column stay clear). Sizes and counts were calibrated so
that straight joint-space interpolation is free on about 15% of the 500 held-out problems
(measured value in docs/arm.md; ``benchmarks/arm_calibration.py`` re-measures it). Few
large obstacles do not get there: free ends then gather in the open space they leave, and
straight interpolation stays free on 35-60% whatever their size; many small floating spheres
(a sieve through the arm's workspace) do. The table
and the clutter are symmetric in law under a turn about the base's z axis.
Each environment draws from its own numpy stream (seed, env_index, stream id), as the
PointMass3D scenes do.
"""
from __future__ import annotations

import numpy as np

from ..geometry.scene import Scene
from .scenes import DEFAULT_SEED, env_rng

GENERATOR_VERSION = "panda-tabletop-v1"
TABLE_HALF = (1.0, 1.0, 0.02)           # m; the table's top face is z = 0
ARM_SPHERES = 35                        # clutter per environment (calibrated)
ARM_BOXES = 6
SPHERE_RADIUS_RANGE = (0.03, 0.06)      # m
BOX_HALF_RANGE = (0.04, 0.10)           # m
REACH_RANGE = (0.25, 0.9)               # m, horizontal distance of centres from the base axis
HEIGHT_RANGE = (0.1, 1.1)               # m, sphere centres above the table
BASE_KEEPOUT = 0.15                     # m, no obstacle closer to the base axis
_TABLETOP_STREAM = 53


def yaw_matrix(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _centre_xy(rng: np.random.Generator, extent: float) -> np.ndarray:
    while True:
        r, a = rng.uniform(*REACH_RANGE), rng.uniform(-np.pi, np.pi)
        if r - extent >= BASE_KEEPOUT:
            return np.array([r * np.cos(a), r * np.sin(a)])


def make_tabletop_scene(env_index: int, n_spheres: int = ARM_SPHERES, n_boxes: int = ARM_BOXES,
                        seed: int = DEFAULT_SEED, size_scale: float = 1.0) -> Scene:
    """The PandaTabletop scene of ``env_index``: the table (box 0) and the clutter, world frame."""
    if n_spheres < 0 or n_boxes < 0:
        raise ValueError(f"obstacle counts must be >= 0, got n_spheres={n_spheres}, n_boxes={n_boxes}")
    if not size_scale > 0:
        raise ValueError(f"size_scale must be positive, got {size_scale}")
    rng = env_rng(env_index, seed, _TABLETOP_STREAM)
    sc, sr = np.zeros((n_spheres, 3)), np.zeros(n_spheres)
    for i in range(n_spheres):
        sr[i] = rng.uniform(*SPHERE_RADIUS_RANGE) * size_scale
        sc[i, :2] = _centre_xy(rng, sr[i])
        sc[i, 2] = rng.uniform(*HEIGHT_RANGE)
    bc, bh = np.zeros((n_boxes + 1, 3)), np.zeros((n_boxes + 1, 3))
    br = np.tile(np.eye(3), (n_boxes + 1, 1, 1))
    bh[0] = TABLE_HALF
    bc[0] = (0.0, 0.0, -TABLE_HALF[2])
    for i in range(1, n_boxes + 1):
        bh[i] = rng.uniform(*BOX_HALF_RANGE, size=3) * size_scale
        bc[i, :2] = _centre_xy(rng, float(np.hypot(bh[i, 0], bh[i, 1])))
        bc[i, 2] = bh[i, 2]
        br[i] = yaw_matrix(rng.uniform(-np.pi, np.pi))
    return Scene(sc, sr, bc, bh, br)


def make_tabletop_scenes(env_indices, **kw) -> Scene:
    """A padded batch of tabletop scenes."""
    return Scene.stack([make_tabletop_scene(int(e), **kw) for e in env_indices])

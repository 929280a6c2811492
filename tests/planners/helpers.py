"""Small fixtures for the planner tests: a few held-out problems, blocked and free ones."""
import numpy as np

from lit_symplan.benchmark import heldout_problems, make_scene
from lit_symplan.constants import ROBOT_RADIUS
from lit_symplan.geometry import path_clearance


def reference_clearance(path, scene) -> float:
    """The torch reference dense check (independent of the numba kernels the planners use)."""
    return float(path_clearance(np.asarray(path, np.float64)[None], scene)[0])


def problems(envs=(250, 251), pairs=5):
    out = []
    for p in heldout_problems(envs=envs, pairs=pairs):
        out.append((make_scene(p.env_index), p))
    return out


def blocked_problems(n=3):
    """Problems whose straight line collides (the interesting ones)."""
    out = []
    for scene, p in problems((250, 251, 252), 10):
        line = np.linspace(p.start, p.goal, 64)
        if reference_clearance(line, scene) < 0:
            out.append((scene, p))
        if len(out) == n:
            break
    return out


def point_in_collision(scene):
    """A point inside the first sphere (sdf < rho)."""
    c = np.asarray(scene.sphere_centers[0], np.float64)
    return c.copy()


RHO = ROBOT_RADIUS

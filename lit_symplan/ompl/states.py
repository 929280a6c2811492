"""The OMPL state space of each of our state spaces, the check that a user's space is one, and
the conversion between OMPL states and numpy.

    r3     RealVectorStateSpace(3), bounds inside [-1.1, 1.1]^3: the workspace cube [-1, 1]^3 and the
           0.1 the project accepts states beyond it (``geometry.validate.WORKSPACE_TOL``; a learned
           sample may leave the cube a little, and the dense check does not mind)
    se3    SE3StateSpace, its R^3 bounds inside the same box; a state is (x, y, z, qw, qx, qy, qz)
    panda  RealVectorStateSpace(7), bounds inside the URDF's joint limits (needs the ``arm`` extra)

A user's bounds may be tighter than that box (each state we return also satisfies the user's
bounds), never wider: the model has not seen what lies outside. ``ompl_space`` uses the box.
"""
from __future__ import annotations

import math

import numpy as np
from ompl import base as ob

from ..constants import WORKSPACE_HIGH, WORKSPACE_LOW
from ..geometry.body import L_BODY_OFFSETS
from ..geometry.validate import WORKSPACE_TOL
from ..planners.ompl_se3 import _set_pose as write_pose

BOUNDS_TOL = 1e-9        # bounds compared at this tolerance (they are typed in as decimals)
OMPL_NAMES = {"r3": "RealVectorStateSpace(3)", "se3": "SE3StateSpace", "panda": "RealVectorStateSpace(7)"}


def trained_bounds(space) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of the box the model of ``space`` plans in: the workspace cube and its
    tolerance for the position of r3 / se3, the joint limits for the arm."""
    if space.name == "panda":
        from ..geometry.panda import panda
        return np.asarray(panda().lower, np.float64), np.asarray(panda().upper, np.float64)
    return np.full(3, WORKSPACE_LOW - WORKSPACE_TOL), np.full(3, WORKSPACE_HIGH + WORKSPACE_TOL)


def _spec(space) -> str:
    lo, hi = trained_bounds(space)
    box = (f"[{lo[0]:g}, {hi[0]:g}]^3" if space.name != "panda" else "the Panda's joint limits")
    return f"{OMPL_NAMES[space.name]} with bounds inside {box}"


def ompl_space(space):
    """A fresh OMPL state space for our ``space`` with the trained bounds (the SE(3) rotation
    weighted 2 r_max, as our experts weight it, so OMPL's distance is our SE(3) metric)."""
    lo, hi = trained_bounds(space)
    if space.name == "r3":
        s = ob.RealVectorStateSpace(3)
    elif space.name == "se3":
        s = ob.SE3StateSpace()
        s.setSubspaceWeight(1, 2.0 * float(np.linalg.norm(L_BODY_OFFSETS, axis=1).max()))
    elif space.name == "panda":
        s = ob.RealVectorStateSpace(7)
    else:
        raise ValueError(f"no OMPL state space for {space!r}")
    b = ob.RealVectorBounds(len(lo))
    for i in range(len(lo)):
        b.setLow(i, float(lo[i]))
        b.setHigh(i, float(hi[i]))
    s.setBounds(b)
    return s


def check_ompl_space(space, ompl_state_space) -> None:
    """ValueError (one line) unless the user's OMPL state space is the one our ``space`` plans in:
    its type, its dimension, bounds inside the trained box."""
    want = _spec(space)
    if space.name == "se3":
        ok_type = isinstance(ompl_state_space, ob.SE3StateSpace)
    else:
        ok_type = type(ompl_state_space) is ob.RealVectorStateSpace
    if not ok_type:
        raise ValueError(f"the checkpoint plans in {space.name} ({want}); the SpaceInformation has "
                         f"{type(ompl_state_space).__name__} '{ompl_state_space.getName()}'")
    n = ompl_state_space.getDimension()
    if space.name != "se3" and n != space.dim:
        raise ValueError(f"the checkpoint plans in {space.name} ({want}); the SpaceInformation's "
                         f"RealVectorStateSpace has dimension {n}")
    bounds = ompl_state_space.getBounds()
    low, high = np.asarray(list(bounds.low), np.float64), np.asarray(list(bounds.high), np.float64)
    lo, hi = trained_bounds(space)
    bad = np.flatnonzero((low < lo - BOUNDS_TOL) | (high > hi + BOUNDS_TOL) | ~(low < high))
    if bad.size:
        i = int(bad[0])
        empty = "" if low[i] < high[i] else " (empty: were they set?)"
        raise ValueError(f"the checkpoint plans in {space.name} ({want}); the SpaceInformation's bounds "
                         f"of coordinate {i} are [{low[i]:g}, {high[i]:g}]{empty}, trained "
                         f"[{lo[i]:g}, {hi[i]:g}]")


def _pose_values(s) -> list:
    r = s.rotation()
    return [s.getX(), s.getY(), s.getZ(), r.w, r.x, r.y, r.z]


def values(space):
    """state -> its numbers as a list of floats (x, y, z[, qw, qx, qy, qz] or the 7 joint angles):
    the fast read, for the checkers OMPL calls on every state and motion."""
    if space.name == "se3":
        return _pose_values
    if space.name == "panda":
        return lambda s: [s[0], s[1], s[2], s[3], s[4], s[5], s[6]]
    return lambda s: [s[0], s[1], s[2]]


def reader(space):
    """state -> (dim,) float64 for our ``space``."""
    read = values(space)
    return lambda s: np.array(read(s), dtype=np.float64)


def writer(space):
    """(state, x (dim,)) -> None: x written into the OMPL state (a pose's quaternion normalised)."""
    if space.name == "se3":
        return write_pose
    n = space.dim

    def write(s, x) -> None:
        v = np.asarray(x, np.float64).tolist()
        for i in range(n):
            s[i] = v[i]
    return write


def check_state(name: str, x):
    """ValueError (one line) for a state (a list or an array of floats) with NaN or inf, else x."""
    if not all(map(math.isfinite, x)):
        raise ValueError(f"{name} state contains NaN or inf: {[float(v) for v in x]}")
    return x

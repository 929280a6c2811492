"""RRT-Connect for the L-body in OMPL's SE3StateSpace: the rigid domain's only ``ompl`` import.

Space: SE3StateSpace with R^3 bounds [-1, 1]^3 and the SO(3) part weighted 2 r_max, so OMPL's
distance |dp| + 2 r_max acos|<q, q'>| equals our SE(3) metric |dp| + r_max * angle (OMPL's SO(3)
distance is the half-angle). Validity: all five spheres at sdf >= rho + margin (compiled).
Motions: an ``ob.MotionValidator`` subclass calling the compiled conservative-advancement
check of the swept body along the geodesic (``collision.pose_segment_free``), so every edge
OMPL accepts is free continuously, not just at OMPL's fixed resolution. OMPL's SE(3)
interpolation (lerp + shortest-arc slerp at the same t) is exactly our geodesic segment.
Shortcutting is OMPL's ``PathSimplifier`` (reduceVertices / partialShortcutPath /
collapseCloseVertices), which checks every new edge with the same validator.

Determinism: before each solve OMPL's process-wide seed is set from the caller's numpy
Generator and a fresh planner is built, so a path is a function of (scene, query, rng state).
"""
from __future__ import annotations

import numpy as np

from ..geometry.body import L_BODY_OFFSETS
from ..geometry.compiled import scene_arrays
from ..geometry.pose_collision import _body_min_sdf, pose_segment_free
from ..geometry.scene import Scene
from .ompl_rrt import (  # one lazy OMPL import, one checked space, solve and termination rule
    CheckedSpace,
    _import_ompl,
)


def _to_pose(s) -> np.ndarray:
    r = s.rotation()
    return np.array([s.getX(), s.getY(), s.getZ(), r.w, r.x, r.y, r.z], dtype=np.float64)


def _set_pose(s, x) -> None:
    s.setXYZ(float(x[0]), float(x[1]), float(x[2]))
    r = s.rotation()
    q = np.asarray(x[3:7], np.float64)
    q = q / np.linalg.norm(q)
    r.w, r.x, r.y, r.z = (float(v) for v in q)


class SE3Context(CheckedSpace):
    """One scene's OMPL SE(3) space information for the body, reused across queries."""

    def __init__(self, scene: Scene, rho: float, min_step: float = 1e-3, offsets=L_BODY_OFFSETS,
                 bound: float = 1.0):
        ob, og, ou = _import_ompl()
        arrs = scene_arrays(scene)
        full = arrs + (int(arrs[1].shape[0]), int(arrs[3].shape[0]))
        off = np.ascontiguousarray(offsets, dtype=np.float64)
        r_max = float(np.linalg.norm(off, axis=1).max())
        space = ob.SE3StateSpace()
        b = ob.RealVectorBounds(3)
        b.setLow(-bound)
        b.setHigh(bound)
        space.setBounds(b)
        space.setSubspaceWeight(1, 2.0 * r_max)
        rho, ms = float(rho), float(min_step)

        def valid(s):
            r = s.rotation()
            return _body_min_sdf(s.getX(), s.getY(), s.getZ(), r.w, r.x, r.y, r.z, off, *full) >= rho

        def swept_body_free(a, b):
            return pose_segment_free(_to_pose(a), _to_pose(b), off, r_max, rho, *full, ms)

        super().__init__(space, valid, swept_body_free, _set_pose, _to_pose)
        self.r_max = r_max

    def distance(self, a, b) -> float:
        """OMPL's own SE(3) distance between poses a, b (7,) (tests check it equals ours)."""
        s, g = self.space.allocState(), self.space.allocState()
        _set_pose(s, a)
        _set_pose(g, b)
        return float(self.space.distance(s, g))

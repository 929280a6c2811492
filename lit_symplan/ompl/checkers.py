"""Our collision check as an OMPL validity checker and motion validator, for one scene.

A state is valid when the robot there has clearance >= 0; a motion a -> b is valid when the
segment, split into ceil(length / SPACING) equal parts (a pose's length |dp| + r_max angle, an
arm's the fastest sphere's travel), has clearance >= 0 at every split point. That is the
evaluator's dense check (``StateSpace.clearance``) one edge at a time: it splits every segment of
a path the same way, so a path OMPL accepts edge by edge is exactly a path the evaluator calls
free, and a learned planner's choice through OMPL is the hybrid's. NaN states are a ValueError.

    ss = scene_setup(space, scene)    # a SimpleSetup on our OMPL space with these checkers
"""
from __future__ import annotations

import numpy as np
from ompl import base as ob
from ompl import geometric as og

from ..constants import ROBOT_RADIUS, SPACING
from ..geometry.body import L_BODY_OFFSETS
from ..geometry.compiled import _path_min_sdf, scene_arrays
from ..geometry.scene import Scene
from .states import check_state, ompl_space, values


def _scene_tail(scene: Scene) -> tuple:
    arrs = scene_arrays(scene)
    return arrs + (int(arrs[1].shape[0]), int(arrs[3].shape[0]))


def path_clearance_fn(space, scene: Scene, rho: float = ROBOT_RADIUS, spacing: float = SPACING):
    """-> f(path (K, dim) float64) -> the dense clearance of that polyline, stopping early once it
    is negative (its sign is exact; below 0 its value is only an upper bound)."""
    if not isinstance(scene, Scene):
        raise ValueError(f"expected a Scene, got {type(scene).__name__}")
    tail, rho, spacing = _scene_tail(scene), float(rho), float(spacing)
    if space.name == "r3":
        return lambda P: _path_min_sdf(P, spacing, *tail, rho) - rho
    if space.name == "se3":
        from ..geometry.pose_collision import pose_path_min_sdf
        off = np.ascontiguousarray(L_BODY_OFFSETS, dtype=np.float64)
        r_max = float(np.linalg.norm(off, axis=1).max())
        return lambda P: pose_path_min_sdf(P, off, spacing, r_max, *tail, rho) - rho
    if space.name == "panda":
        from ..geometry.arm_collision import arm_arrays
        from ..geometry.arm_collision import path_clearance as arm_path_clearance
        from ..geometry.panda import panda
        arm, lo, hi = arm_arrays(), np.asarray(panda().lower), np.asarray(panda().upper)

        def arm_clearance(P):
            if (P < lo).any() or (P > hi).any():      # outside the joint limits, as arm_clearance says
                return float(np.maximum(np.maximum(lo - P, P - hi), 0.0).max()) * -1.0
            return arm_path_clearance(P, spacing, *arm, *tail, 0.0)
        return arm_clearance
    raise ValueError(f"no collision check for {space!r}")


class SceneChecker:
    """Validity and motion checks of one scene in our ``space``, installed on a SpaceInformation.

    ``install(si)`` sets both on si (call before ``si.setup()``); the object keeps the motion
    validator alive as long as it lives."""

    def __init__(self, space, scene: Scene, rho: float = ROBOT_RADIUS):
        clearance, read = path_clearance_fn(space, scene, rho), values(space)
        self.space, self.clearance = space, clearance

        def valid(s) -> bool:
            return bool(clearance(np.array((check_state("a", read(s)),))) >= 0.0)

        class DenseMotion(ob.MotionValidator):
            def checkMotion(self, a, b) -> bool:       # once per edge: lists of floats, one array
                P = np.array((check_state("a", read(a)), check_state("a", read(b))))
                return bool(clearance(P) >= 0.0)

        self.valid, self._motion_class, self.motion = valid, DenseMotion, None

    def install(self, si) -> None:
        si.setStateValidityChecker(self.valid)
        self.motion = self._motion_class(si)
        si.setMotionValidator(self.motion)


def scene_setup(space, scene: Scene, rho: float = ROBOT_RADIUS):
    """-> (SimpleSetup on ``ompl_space(space)`` with our checks of ``scene``, the SceneChecker)."""
    ss = og.SimpleSetup(ompl_space(space))
    checker = SceneChecker(space, scene, rho)
    checker.install(ss.getSpaceInformation())
    return ss, checker

"""Classical planners: the straight-line floor, RRT-Connect (OMPL), shortcutting, arc-length
resampling, CHOMP, TrajOpt and the expert pipeline that makes the training data.

Every planner has ``plan(scene, start, goal, rng) -> PlanResult`` with a (64, 3) float64 path,
path[0] == start and path[-1] == goal exactly, or a failure with a reason. ``PLANNERS`` maps the
CLI's names to the classes (constructible with no arguments = the documented defaults); it is
meant for the command-line boundary only, and ``planners_for(space)`` gives each state space's
(the rigid body: "geodesic" and the SE(3) "expert", with (64, 7) pose paths; the Panda:
"straight", joint-space "chomp" and the joint-space "expert", with (64, 7) joint paths). ``Hybrid`` (a
learned sampler with CHOMP repair and the expert as fallback) needs a sampler, so it is not in
``PLANNERS``: ``evaluate --planner hybrid --ckpt C`` builds it.
"""
from ..geometry.spaces import ArmJoints, SE3Poses
from .arm_chomp import ArmCHOMP
from .arm_expert import ArmExpert
from .base import ClassicalPlanner, PlanResult
from .chomp import CHOMP
from .expert import Expert
from .hybrid import Hybrid
from .ompl_rrt import RRTConnect
from .resample import resample_uniform
from .rigid_expert import RigidExpert
from .shortcut import shortcut
from .straight import StraightLine
from .trajopt import TrajOpt

PLANNERS = {"straight": StraightLine, "rrt_connect": RRTConnect, "chomp": CHOMP,
            "trajopt": TrajOpt, "expert": Expert}


def pose_geodesic() -> StraightLine:
    return StraightLine(space=SE3Poses())


POSE_PLANNERS = {"geodesic": pose_geodesic, "expert": RigidExpert}


def arm_straight() -> StraightLine:
    return StraightLine(space=ArmJoints())


ARM_PLANNERS = {"straight": arm_straight, "chomp": ArmCHOMP, "expert": ArmExpert}   # URDF loaded on use


def planners_for(space) -> dict:
    """{name: factory} of the classical planners of ``space`` (``StateSpace.name``), as the CLI
    names them; ValueError for a space without any."""
    by_space = {"r3": PLANNERS, "se3": POSE_PLANNERS, "panda": ARM_PLANNERS}   # now: tests swap PLANNERS
    if space.name not in by_space:
        raise ValueError(f"no classical planners for {space!r}")
    return by_space[space.name]

__all__ = ["PlanResult", "ClassicalPlanner", "StraightLine", "RRTConnect", "shortcut",
           "resample_uniform", "CHOMP", "TrajOpt", "Expert", "Hybrid", "RigidExpert", "PLANNERS",
           "POSE_PLANNERS", "planners_for"]

"""Classical planners: the straight-line floor, RRT-Connect (OMPL), shortcutting, arc-length
resampling, CHOMP, TrajOpt and the expert pipeline that makes the training data.

Every planner has ``plan(scene, start, goal, rng) -> PlanResult`` with a (64, 3) float64 path,
path[0] == start and path[-1] == goal exactly, or a failure with a reason. ``PLANNERS`` maps the
CLI's names to the classes (constructible with no arguments = the documented defaults); it is
meant for the command-line boundary only.
"""
from .base import ClassicalPlanner, PlanResult
from .chomp import CHOMP
from .expert import Expert
from .ompl_rrt import RRTConnect
from .resample import resample_uniform
from .shortcut import shortcut
from .straight import StraightLine
from .trajopt import TrajOpt

PLANNERS = {"straight": StraightLine, "rrt_connect": RRTConnect, "chomp": CHOMP,
            "trajopt": TrajOpt, "expert": Expert}

__all__ = ["PlanResult", "ClassicalPlanner", "StraightLine", "RRTConnect", "shortcut",
           "resample_uniform", "CHOMP", "TrajOpt", "Expert", "PLANNERS"]

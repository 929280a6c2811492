"""Classical planners: the straight-line floor, RRT-Connect (OMPL), shortcutting, arc-length
resampling, CHOMP, TrajOpt and the expert pipeline that makes the training data.

Every planner has ``plan(scene, start, goal, rng) -> PlanResult`` with a (64, 3) float64 path,
path[0] == start and path[-1] == goal exactly, or a failure with a reason. ``PLANNERS`` maps the
CLI's names to the classes (constructible with no arguments = the documented defaults); it is
meant for the command-line boundary only. ``Hybrid`` (a learned sampler with CHOMP repair and
the expert as fallback) needs a sampler, so it is not in ``PLANNERS``: ``evaluate --planner
hybrid --ckpt C`` builds it.
"""
from .base import ClassicalPlanner, PlanResult
from .chomp import CHOMP
from .expert import Expert
from .hybrid import Hybrid
from .ompl_rrt import RRTConnect
from .resample import resample_uniform
from .shortcut import shortcut
from .straight import StraightLine
from .trajopt import TrajOpt

PLANNERS = {"straight": StraightLine, "rrt_connect": RRTConnect, "chomp": CHOMP,
            "trajopt": TrajOpt, "expert": Expert}

__all__ = ["PlanResult", "ClassicalPlanner", "StraightLine", "RRTConnect", "shortcut",
           "resample_uniform", "CHOMP", "TrajOpt", "Expert", "Hybrid", "PLANNERS"]

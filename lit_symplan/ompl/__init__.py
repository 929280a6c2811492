"""lit_symplan inside OMPL: a learned planner as an ``ompl.base.Planner`` (``LearnedPlanner``),
our collision check as OMPL checkers (``scene_setup``), and OMPL's benchmark harness on our
held-out problems (``harness``). The only package besides the classical planners that imports
``ompl``; importing it imports ``ompl`` (the ``ompl`` 2.x wheel). docs/ompl.md shows its use.
"""
from .checkers import SceneChecker, scene_setup
from .planner import LearnedPlanner
from .states import check_ompl_space, ompl_space

__all__ = ["LearnedPlanner", "SceneChecker", "scene_setup", "ompl_space", "check_ompl_space"]

"""Each state space's expert planner, keyed by ``StateSpace.name`` (geometry never imports
planners): the point mass's RRT-Connect + shortcut + resample + CHOMP, the body's OMPL SE(3)
pipeline, the arm's joint-space RRT-Connect (each imported when first asked for). A new state
space registers its expert here (``register_expert``)."""
from __future__ import annotations

from typing import Callable

EXPERTS: dict[str, Callable] = {}


def _point():
    from .expert import Expert
    return Expert


def _pose():
    from .rigid_expert import RigidExpert
    return RigidExpert


def _arm():
    from .arm_expert import ArmExpert  # needs the arm extra
    return ArmExpert


LAZY: dict[str, Callable[[], Callable]] = {"r3": _point, "se3": _pose, "panda": _arm}


def register_expert(space_name: str, factory: Callable) -> None:
    """``factory(**kwargs)`` builds the space's expert (``plan(scene, start, goal, rng)``)."""
    EXPERTS[str(space_name)] = factory


def expert_for(space, **kwargs):
    """The expert planner of a state space (or its name); ValueError for an unknown one."""
    name = space if isinstance(space, str) else space.name
    if name not in EXPERTS and name in LAZY:
        EXPERTS[name] = LAZY[name]()
    if name not in EXPERTS:
        known = sorted(set(EXPERTS) | set(LAZY))
        raise ValueError(f"no expert planner for state space {name!r} (known: {known}; "
                         f"register_expert adds one)")
    return EXPERTS[name](**kwargs)

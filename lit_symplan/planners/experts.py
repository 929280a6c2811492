"""Each state space's expert planner, keyed by ``StateSpace.name`` (geometry never imports
planners): the point mass's RRT-Connect + shortcut + resample + CHOMP, the body's OMPL SE(3)
pipeline. A new state space registers its expert here (``register_expert``)."""
from __future__ import annotations

from typing import Callable

EXPERTS: dict[str, Callable] = {}


def register_expert(space_name: str, factory: Callable) -> None:
    """``factory(**kwargs)`` builds the space's expert (``plan(scene, start, goal, rng)``)."""
    EXPERTS[str(space_name)] = factory


def expert_for(space, **kwargs):
    """The expert planner of a state space (or its name); ValueError for an unknown one."""
    if not EXPERTS:
        from .expert import Expert
        from .rigid_expert import RigidExpert
        EXPERTS.setdefault("r3", Expert)
        EXPERTS.setdefault("se3", RigidExpert)
    name = space if isinstance(space, str) else space.name
    if name not in EXPERTS:
        raise ValueError(f"no expert planner for state space {name!r} (known: {sorted(EXPERTS)}; "
                         f"register_expert adds one)")
    return EXPERTS[name](**kwargs)

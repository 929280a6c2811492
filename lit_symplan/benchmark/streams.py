"""Each state space's benchmark: its scenes and which start-goal pairs its robot draws.

The geometry layer knows how a state moves and collides, not how the benchmark draws problems
for it; this registry, keyed by ``StateSpace.name``, says that, so geometry never imports the
benchmark. A new state space registers its ``SpaceProblems`` here (``register_problems``); the
arm's is built when first asked for (it needs the ``arm`` extra).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..constants import N_BOXES, N_SPHERES
from .problems import POINT_PAIRS, PairStreams, Problem
from .rigid_problems import POSE_PAIRS
from .scenes import DEFAULT_SEED, make_scene


def _default_layout(n_spheres: int, n_boxes: int):
    """scene keyword arguments of a layout with these obstacle counts ({} for the paper's)."""
    return {} if (n_spheres, n_boxes) == (N_SPHERES, N_BOXES) else dict(n_spheres=n_spheres, n_boxes=n_boxes)


@dataclass
class SpaceProblems:
    """One robot's benchmark: pairs on the held-out and training streams, the scene of an
    environment, and the scene arguments of a stored layout's obstacle counts."""
    pairs: PairStreams
    scene: Callable = make_scene                  # (env_index, seed=..., **scene_kw) -> Scene
    layout: Callable = _default_layout            # (n_spheres, n_boxes) -> scene_kw


class _FunctionPairs:
    """A ``PairStreams`` face over a robot's own (held-out, training) problem functions."""

    def __init__(self, heldout: Callable, training: Callable):
        self._heldout, self._training = heldout, training

    def heldout_problems(self, envs, pairs: int, seed: int = DEFAULT_SEED, **scene_kw) -> list[Problem]:
        return self._heldout(envs, pairs, seed, **scene_kw)

    def training_pairs(self, env_index: int, pairs: int, seed: int = DEFAULT_SEED, scene=None, **scene_kw):
        return self._training(env_index, pairs, seed, scene, **scene_kw)


def _arm() -> SpaceProblems:
    """The Panda's tabletop benchmark (box 0 of a stored layout is the table)."""
    from . import arm_problems
    from .tabletop import ARM_BOXES, ARM_SPHERES, make_tabletop_scene

    def layout(n_spheres: int, n_boxes: int):
        paper = (n_spheres, n_boxes) == (ARM_SPHERES, ARM_BOXES + 1)
        return {} if paper else dict(n_spheres=n_spheres, n_boxes=n_boxes - 1)
    pairs = _FunctionPairs(arm_problems.arm_heldout_problems, arm_problems.arm_training_pairs)
    return SpaceProblems(pairs, scene=make_tabletop_scene, layout=layout)


PROBLEMS: dict[str, SpaceProblems] = {"r3": SpaceProblems(POINT_PAIRS), "se3": SpaceProblems(POSE_PAIRS)}
LAZY: dict[str, Callable[[], SpaceProblems]] = {"panda": _arm}


def register_problems(space_name: str, problems: SpaceProblems) -> None:
    """Give a new state space its benchmark."""
    PROBLEMS[str(space_name)] = problems


def problems_of(space) -> SpaceProblems:
    """The ``SpaceProblems`` of a state space (or its name); ValueError for an unknown one."""
    name = space if isinstance(space, str) else space.name
    if name not in PROBLEMS and name in LAZY:
        PROBLEMS[name] = LAZY[name]()
    if name not in PROBLEMS:
        raise ValueError(f"no benchmark problems for state space {name!r} (known: "
                         f"{sorted(set(PROBLEMS) | set(LAZY))}; register_problems adds one)")
    return PROBLEMS[name]


def scene_for(space, env_index: int, seed: int = DEFAULT_SEED, **scene_kw):
    """The scene of environment ``env_index`` the space's problems live in."""
    return problems_of(space).scene(env_index, seed=seed, **scene_kw)


def heldout_problems_for(space, envs, pairs: int, seed: int = DEFAULT_SEED, **scene_kw) -> list[Problem]:
    """The held-out ``Problem`` list of these environments (``pairs`` each) for the space's robot."""
    return problems_of(space).pairs.heldout_problems(envs, pairs, seed, **scene_kw)


def heldout_problem_named(space, spec: str, seed: int = DEFAULT_SEED):
    """The held-out problem that ``spec`` names as "env/pair" (e.g. "281/1") -> (Problem, its scene);
    a ValueError of one line for a spec that is not env/pair or names no held-out problem."""
    try:
        env, pair = (int(v) for v in str(spec).split("/"))
    except ValueError:
        raise ValueError(f"problem {spec!r} is not env/pair such as 281/1") from None
    probs = [] if pair < 0 else [p for p in heldout_problems_for(space, [env], pair + 1, seed)
                                 if p.pair_index == pair]
    if not probs:
        raise ValueError(f"no held-out problem {spec}")
    return probs[0], scene_for(space, env, seed=seed)


def training_pairs_for(space, env_index: int, pairs: int, seed: int = DEFAULT_SEED, scene=None, **scene_kw):
    """One environment's first ``pairs`` training pairs -> (start (P, dim), goal (P, dim))."""
    return problems_of(space).pairs.training_pairs(env_index, pairs, seed, scene, **scene_kw)


def problem_pairs(space, env_index: int, pairs: int, stream: str, n_spheres: int = N_SPHERES,
                  n_boxes: int = N_BOXES, seed: int | None = None):
    """(pairs, 2 dim) [start | goal] of an environment's held-out ("heldout") or training
    ("training") stream on the layout with these obstacle counts; None where no such stream
    exists (training pairs of a regenerated layout). What ``eval.results.check_benchmark``
    compares a file's queries with."""
    seed = DEFAULT_SEED if seed is None else seed
    kw = problems_of(space).layout(n_spheres, n_boxes)
    if stream == "heldout":
        probs = heldout_problems_for(space, [env_index], pairs, seed, **kw)
        return np.array([np.concatenate([p.start, p.goal]) for p in probs])
    if stream != "training":
        raise ValueError(f"stream must be 'heldout' or 'training', got {stream!r}")
    if kw:
        return None
    s, g = training_pairs_for(space, env_index, pairs, seed)
    return np.concatenate([s, g], axis=1)

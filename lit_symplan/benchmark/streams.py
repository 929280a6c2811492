"""Each state space's problems: which start-goal pairs its robot draws, on which random streams.

The geometry layer knows how a state moves and collides, not how the benchmark draws problems
for it; this registry, keyed by ``StateSpace.name``, says that, so geometry never imports the
benchmark. A new state space registers its ``PairStreams`` here (``register_streams``).
"""
from __future__ import annotations

import numpy as np

from ..constants import N_BOXES, N_SPHERES
from .problems import POINT_PAIRS, PairStreams, Problem
from .rigid_problems import POSE_PAIRS
from .scenes import DEFAULT_SEED

STREAMS: dict[str, PairStreams] = {"r3": POINT_PAIRS, "se3": POSE_PAIRS}


def register_streams(space_name: str, streams: PairStreams) -> None:
    """Give a new state space its problems (``streams.sampler(scene, n, rng) -> (start, goal)``)."""
    STREAMS[str(space_name)] = streams


def pair_streams(space) -> PairStreams:
    """The ``PairStreams`` of a state space (or its name); ValueError for an unknown one."""
    name = space if isinstance(space, str) else space.name
    if name not in STREAMS:
        raise ValueError(f"no benchmark problems for state space {name!r} (known: {sorted(STREAMS)}; "
                         f"register_streams adds one)")
    return STREAMS[name]


def heldout_problems_for(space, envs, pairs: int, seed: int = DEFAULT_SEED, **scene_kw) -> list[Problem]:
    """The held-out ``Problem`` list of these environments (``pairs`` each) for the space's robot."""
    return pair_streams(space).heldout_problems(envs, pairs, seed, **scene_kw)


def training_pairs_for(space, env_index: int, pairs: int, seed: int = DEFAULT_SEED, scene=None, **scene_kw):
    """One environment's first ``pairs`` training pairs -> (start (P, dim), goal (P, dim))."""
    return pair_streams(space).training_pairs(env_index, pairs, seed, scene, **scene_kw)


def problem_pairs(space, env_index: int, pairs: int, stream: str, n_spheres: int = N_SPHERES,
                  n_boxes: int = N_BOXES, seed: int | None = None):
    """(pairs, 2 dim) [start | goal] of an environment's held-out ("heldout") or training
    ("training") stream on the layout with these obstacle counts; None where no such stream
    exists (training pairs of a regenerated layout). What ``eval.results.check_benchmark``
    compares a file's queries with."""
    seed = DEFAULT_SEED if seed is None else seed
    paper = (n_spheres, n_boxes) == (N_SPHERES, N_BOXES)
    kw = {} if paper else dict(n_spheres=n_spheres, n_boxes=n_boxes)
    if stream == "heldout":
        probs = heldout_problems_for(space, [env_index], pairs, seed, **kw)
        return np.array([np.concatenate([p.start, p.goal]) for p in probs])
    if stream != "training":
        raise ValueError(f"stream must be 'heldout' or 'training', got {stream!r}")
    if kw:
        return None
    s, g = training_pairs_for(space, env_index, pairs, seed)
    return np.concatenate([s, g], axis=1)

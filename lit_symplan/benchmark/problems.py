"""Start-goal problems: held-out (envs 250..299 x 10 pairs = the paper's 500) and training.

A pair is drawn uniformly in [-SAMPLE_BOUND, SAMPLE_BOUND]^3 by rejection: both ends need
sdf >= rho (free for the robot sphere) and |g - s| >= MIN_SEPARATION. Held-out and training
pairs use different random streams, so no training pair can coincide with a test pair.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..constants import HELDOUT_ENVS, HELDOUT_PAIRS, N_ENVS, ROBOT_RADIUS
from ..geometry.compiled import scene_arrays, sdf_point
from ..geometry.scene import Scene
from .scenes import DEFAULT_SEED, env_rng, make_scene

SAMPLE_BOUND = 0.95
MIN_SEPARATION = 1.0
_HELDOUT_STREAM = 23
# sha256 (problems_hash) of the 500 held-out problems, generator "pointmass3d-v1": every reported
# number is on these; a run whose metrics.json records another hash was measured on other problems.
HELDOUT_SHA256 = "b4ca3e0b6a5982269f853687976c694bffda3c8c8dbcb7a326a0de5e1e42b44e"
_TRAIN_STREAM = 37
_MAX_TRIES = 1000


@dataclass(frozen=True)
class Problem:
    env_index: int
    start: np.ndarray     # (3,) a point, or (7,) a pose of the rigid body (rigid_problems)
    goal: np.ndarray
    pair_index: int = 0

    def __repr__(self) -> str:
        return (f"Problem(env={self.env_index}, pair={self.pair_index}, start={np.round(self.start, 3)}, "
                f"goal={np.round(self.goal, 3)})")


def rejection_pairs(n_pairs: int, draw, free, min_separation: float, max_tries: int):
    """n_pairs (start, goal) by rejection: ``draw()`` -> a candidate (s, g), kept when the positions
    are at least min_separation apart and ``free(s, g)``. Shared by the point mass and the body."""
    if n_pairs < 0:
        raise ValueError(f"n_pairs must be >= 0, got {n_pairs}")
    starts, goals = [], []
    tries = 0
    while len(starts) < n_pairs:
        tries += 1
        if tries > max_tries * max(n_pairs, 1):
            raise ValueError(f"could not sample {n_pairs} free start-goal pairs (scene too cluttered?)")
        s, g = draw()
        if np.linalg.norm(g[:3] - s[:3]) < min_separation or not free(s, g):
            continue
        starts.append(s)
        goals.append(g)
    dim = len(starts[0]) if starts else 3
    return np.array(starts).reshape(-1, dim), np.array(goals).reshape(-1, dim)


def sample_pairs(scene: Scene, n_pairs: int, rng: np.random.Generator, rho: float = ROBOT_RADIUS,
                 min_separation: float = MIN_SEPARATION, bound: float = SAMPLE_BOUND):
    """n_pairs (start, goal) in free space -> (n_pairs, 3), (n_pairs, 3)."""
    arrs = scene_arrays(scene)
    ns, nbx = arrs[1].shape[0], arrs[3].shape[0]

    def free(s, g):        # serial kernel: a parallel launch per candidate costs ~15 ms under load
        return min(sdf_point(s[0], s[1], s[2], *arrs, ns, nbx),
                   sdf_point(g[0], g[1], g[2], *arrs, ns, nbx)) >= rho

    return rejection_pairs(n_pairs, lambda: rng.uniform(-bound, bound, size=(2, 3)), free, min_separation,
                           _MAX_TRIES)


def env_problems(env_index: int, n_pairs: int, stream: int, seed: int = DEFAULT_SEED,
                 scene: Scene | None = None, sampler=sample_pairs, scene_maker=make_scene,
                 **scene_kw) -> list[Problem]:
    """The first n_pairs problems of one environment's ``stream``, drawn by ``sampler`` in the
    scene ``scene_maker(env_index, seed=seed, **scene_kw)`` (the PointMass3D scenes by default)."""
    scene = scene_maker(env_index, seed=seed, **scene_kw) if scene is None else scene
    s, g = sampler(scene, n_pairs, env_rng(env_index, seed, stream))
    return [Problem(env_index, s[i], g[i], i) for i in range(n_pairs)]


def heldout_problems(envs=HELDOUT_ENVS, pairs: int = HELDOUT_PAIRS, seed: int = DEFAULT_SEED,
                     stream: int = _HELDOUT_STREAM, sampler=sample_pairs, scene_maker=make_scene,
                     **scene_kw) -> list[Problem]:
    """The held-out evaluation problems: by default 50 envs (250..299) x 10 pairs = 500."""
    out: list[Problem] = []
    for e in envs:
        out.extend(env_problems(int(e), pairs, stream, seed, sampler=sampler, scene_maker=scene_maker,
                                **scene_kw))
    return out


def training_pairs(env_index: int, n_pairs: int, seed: int = DEFAULT_SEED, scene: Scene | None = None,
                   stream: int = _TRAIN_STREAM, sampler=sample_pairs, scene_maker=make_scene, **scene_kw):
    """Training start-goal pairs of one environment -> (start (P,3), goal (P,3))."""
    scene = scene_maker(env_index, seed=seed, **scene_kw) if scene is None else scene
    return sampler(scene, n_pairs, env_rng(env_index, seed, stream))


@dataclass(frozen=True)
class PairStreams:
    """How one robot's start-goal pairs are drawn: ``sampler(scene, n, rng) -> (start, goal)`` on
    the held-out and the training random streams (registered per state space in ``benchmark.streams``)."""
    sampler: Callable
    heldout: int
    training: int

    def heldout_problems(self, envs, pairs: int, seed: int = DEFAULT_SEED, **scene_kw) -> list[Problem]:
        return heldout_problems(envs, pairs, seed, self.heldout, self.sampler, **scene_kw)

    def training_pairs(self, env_index: int, pairs: int, seed: int = DEFAULT_SEED, scene: Scene | None = None,
                       **scene_kw):
        return training_pairs(env_index, pairs, seed, scene, self.training, self.sampler, **scene_kw)


POINT_PAIRS = PairStreams(sample_pairs, _HELDOUT_STREAM, _TRAIN_STREAM)


def problems_hash(problems: list[Problem]) -> str:
    """sha256 of the problems' env indices and float64 coordinates rounded to 1e-12."""
    h = hashlib.sha256()
    for p in problems:
        h.update(np.int64(p.env_index).tobytes())
        h.update(np.round(np.asarray(p.start, np.float64), 12).tobytes())
        h.update(np.round(np.asarray(p.goal, np.float64), 12).tobytes())
    return h.hexdigest()


def parse_env_range(spec: str) -> list[int]:
    """'250-299' or '250,251,260-262' -> list of env indices (ValueError on bad specs, on an
    environment outside 0..N_ENVS-1 and on one listed twice)."""
    out: list[int] = []
    try:
        for part in str(spec).split(","):
            part = part.strip()
            if "-" in part:
                a, b = part.split("-")
                a, b = int(a), int(b)
                if b < a:
                    raise ValueError
                out.extend(range(a, b + 1))
            elif part:
                out.append(int(part))
    except ValueError:
        raise ValueError(f"bad environment range {spec!r}: use e.g. '250-299' or '250,252,260-262'") from None
    if any(e < 0 for e in out) or not out:
        raise ValueError(f"bad environment range {spec!r}")
    for e in out:
        if e >= N_ENVS:
            raise ValueError(f"bad environment range {spec!r}: env {e}, outside 0..{N_ENVS - 1}")
    dup = sorted({e for e in out if out.count(e) > 1})
    if dup:
        raise ValueError(f"bad environment range {spec!r}: env {dup[0]} is listed twice")
    return out

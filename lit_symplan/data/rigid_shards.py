"""Rigid-body expert shards: the point-mass shard format (``data/shards.py``) plus the orientation keys.

One ``env_XXXX.npz`` per environment, written atomically by ``data.shards.save_shard``:

    scene keys (``SCENE_KEYS``), env_index ()
    start (P, 3), goal (P, 3), paths (P, M, 64, 3)      positions: any point-mass reader works
    start_pose (P, 7), goal_pose (P, 7), paths_pose (P, M, 64, 7)   full poses (x, y, z, qw..qz)
    n_valid (P,)          runs that succeeded; entries j >= n_valid repeat earlier ones
    reversed (P,) bool    row is the time reversal of the previous row (start and goal swapped)
    body_offsets (5, 3), state_space "se3", generator "rigid-expert-v1"

Pair p of env e is drawn from the env's rigid training stream; its runs use one generator
rng(seed, e, p, PAIR_STREAM), so shards are reproducible and independent of the order of work.
A pair whose runs all fail is dropped (counted in the returned stats). A rerun skips shards
that already load cleanly.
"""
from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np

from ..benchmark.rigid_problems import rigid_training_pairs
from ..benchmark.scenes import DEFAULT_SEED, make_scene
from ..constants import N_WAYPOINTS
from ..geometry.body import L_BODY_OFFSETS
from ..geometry.pose_collision import pose_clearance
from ..geometry.poses import check_poses, reverse_trajectory
from ..planners.rigid_expert import RigidExpert
from .shards import load_shard, save_shard, shard_name

GENERATOR = "rigid-expert-v1"
PAIR_STREAM = 101
RIGID_KEYS = ("start_pose", "goal_pose", "paths_pose", "n_valid", "reversed", "body_offsets", "state_space")


def generate_env(env_index: int, pairs: int, runs_per_pair: int, expert: RigidExpert | None = None,
                 seed: int = DEFAULT_SEED, reversals: bool = True, scene_kw: dict | None = None):
    """Expert data of one environment -> (arrays dict for ``save_shard``, stats Counter)."""
    if pairs < 1 or runs_per_pair < 1:
        raise ValueError(f"need pairs >= 1 and runs_per_pair >= 1, got {pairs}, {runs_per_pair}")
    expert = RigidExpert() if expert is None else expert
    scene = make_scene(env_index, **(scene_kw or {}))
    starts, goals = rigid_training_pairs(env_index, pairs, scene=scene)
    rows_s, rows_g, rows_x, n_valid, rev = [], [], [], [], []
    stats: Counter = Counter()
    for p in range(pairs):
        rng = np.random.default_rng([int(seed), int(env_index), p, PAIR_STREAM])
        ok = []
        for _ in range(runs_per_pair):
            r = expert.plan(scene, starts[p], goals[p], rng)
            stats["runs"] += 1
            if r.success and r.path is not None:
                ok.append(r.path)
            else:
                stats[f"fail: {r.reason}"] += 1
        if not ok:
            stats["pairs_dropped"] += 1
            continue
        X = np.stack([ok[j % len(ok)] for j in range(runs_per_pair)])        # (M, 64, 7)
        rows_s.append(starts[p])
        rows_g.append(goals[p])
        rows_x.append(X)
        n_valid.append(len(ok))
        rev.append(False)
        if reversals:
            rows_s.append(goals[p])
            rows_g.append(starts[p])
            rows_x.append(reverse_trajectory(X))
            n_valid.append(len(ok))
            rev.append(True)
    if not rows_x:
        raise ValueError(f"env {env_index}: the expert solved none of its {pairs} pairs")
    S, G, X = np.stack(rows_s), np.stack(rows_g), np.stack(rows_x)
    check_poses("paths_pose", X, N_WAYPOINTS)
    stats["pairs_kept"] = int((~np.array(rev)).sum())
    arrays = dict(start_pose=S, goal_pose=G, paths_pose=X, n_valid=np.array(n_valid, np.int64),
                  reversed=np.array(rev, bool), body_offsets=np.asarray(L_BODY_OFFSETS),
                  state_space=np.array("se3"), generator=np.array(GENERATOR))
    return scene, arrays, stats


def write_env(out, env_index: int, pairs: int, runs_per_pair: int, expert: RigidExpert | None = None,
              seed: int = DEFAULT_SEED, reversals: bool = True, scene_kw: dict | None = None,
              overwrite: bool = False):
    """Generate and atomically write ``out/env_XXXX.npz``; skip (stats None) if it loads cleanly."""
    path = Path(out) / shard_name(env_index)
    if path.exists() and not overwrite:
        try:
            load_rigid_shard(path)
            return path, None
        except ValueError:
            pass                                          # corrupt or partial: regenerate
    scene, a, stats = generate_env(env_index, pairs, runs_per_pair, expert, seed, reversals, scene_kw)
    X = a["paths_pose"]
    save_shard(path, scene, a["start_pose"][:, :3], a["goal_pose"][:, :3], X[..., :3], env_index,
               **{k: a[k] for k in a})
    return path, stats


def is_pose_shard(d: dict) -> bool:
    """Whether a loaded shard holds rigid-body poses (its ``state_space`` is "se3")."""
    return str(np.asarray(d.get("state_space", "r3"))) == "se3"


def check_pose_shard(d: dict, path) -> dict:
    """The rigid keys of a loaded shard, checked; ValueError naming the file if any is missing or off."""
    missing = [k for k in RIGID_KEYS if k not in d]
    if missing:
        raise ValueError(f"shard {path} is not a rigid shard: missing keys {missing}")
    X = d["paths_pose"]
    if X.shape[:-1] != d["paths"].shape[:-1] or X.shape[-1] != 7:
        raise ValueError(f"shard {path}: paths_pose {X.shape} does not match paths {d['paths'].shape}")
    if not np.allclose(X[..., :3], d["paths"]):
        raise ValueError(f"shard {path}: paths_pose positions disagree with paths")
    check_poses(f"shard {path} paths_pose", X)
    return d


def load_rigid_shard(path) -> dict:
    """``load_shard`` plus the rigid keys (``check_pose_shard``)."""
    return check_pose_shard(load_shard(path), path)


def verify_shard(path) -> np.ndarray:
    """Recompute the dense clearance of every stored path -> (P, M) clearances."""
    d = load_rigid_shard(path)
    from ..geometry.scene import Scene
    scene = Scene.from_dict(d)
    X = d["paths_pose"]
    return pose_clearance(X.reshape(-1, *X.shape[-2:]), scene).reshape(X.shape[:2])

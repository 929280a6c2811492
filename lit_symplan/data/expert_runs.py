"""One unit of generation work: the expert runs of a chunk of start-goal pairs of one env.

Every state space runs through here; what differs (the scene, the pairs, the dense check, D = 3
for the point mass or 7 for poses and joint angles) comes from the config's ``ExpertData``
(``data.expert_data``).
For pair p of environment e (``expert_data.pairs(e, P, ...)[p]``) the planner is run
``runs_per_pair`` times with one generator ``np.random.default_rng([seed, e, p, PAIR_STREAM])``,
so a pair's paths depend on (config, e, p) alone, never on the worker, the chunking or the
order in which work is done. Every returned path is filtered before it is stored:

    valid(x)  <=>  success claimed, x is a finite (64, D) array of valid states,
                   |x_0 - s|_inf <= ENDPOINT_ATOL, |x_63 - g|_inf <= ENDPOINT_ATOL,
                   the space's dense-check clearance >= 0, for x and reversed x

(``ExpertData.clearance``: sdf - rho along the polyline resampled at 0.01 for the point mass,
the five body spheres along the SE(3) geodesics for poses, the arm's sphere cover along the
joint-space segments, negative outside the joint limits; both directions are checked so that
``--verify`` on the stored reversal can never disagree by a rounding of the sample points).
A run that fails any test counts as a failure under a reason; it is never retried. A pair
keeps its V valid runs when V >= min_valid_runs and is dropped (and counted) otherwise.

Rows written for a kept pair, with M = runs_per_pair (the shard layout of ``generate.py``):
    forward row:  start = s, goal = g, paths[j] = valid[j mod V]                    (M, 64, D)
    reverse row:  start = g, goal = s, paths[j] = valid[j mod V][::-1]   (if reversals)
with ``n_valid = V``: entries j >= V repeat earlier ones, so a consumer can take paths[:V].
The chunk is written atomically to ``<out>/.partial/env_XXXX/chunk_YYYY.npz``; its sha256
comes back with its statistics, and the generator reuses a chunk on resume only when its
manifest recorded that digest.
"""
from __future__ import annotations

import json
import time
from collections import Counter
from pathlib import Path

import numpy as np

from ..constants import N_WAYPOINTS
from ..planners.base import PlanResult
from .config import GenerateConfig, build_planner
from .expert_data import ExpertData
from .shards import atomic_write_bytes, savez_deterministic, sha256_file

PAIR_STREAM = 101            # keeps planner draws apart from the benchmark's scene/pair streams
ENDPOINT_ATOL = 1e-6
CHUNK_KEYS = ("start", "goal", "paths", "n_valid", "pair_index", "reversed")


def partial_dir(out, env: int) -> Path:
    return Path(out) / ".partial" / f"env_{int(env):04d}"


def chunk_path(out, env: int, chunk: int) -> Path:
    return partial_dir(out, env) / f"chunk_{int(chunk):04d}.npz"


def pair_rng(seed: int, env: int, pair: int) -> np.random.Generator:
    return np.random.default_rng([int(seed), int(env), int(pair), PAIR_STREAM])


def env_scene(cfg: GenerateConfig, env: int):
    """The scene env's data is planned in: the space's (``ExpertData.scene``; the PointMass3D
    scene, or the arm's tabletop) for the config's ``scene`` keys."""
    return cfg.expert_data.scene(env, cfg.scene)


def env_scene_and_pairs(cfg: GenerateConfig, env: int):
    """The scene of env and its P training pairs -> (Scene, start (P,D), goal (P,D))."""
    scene = env_scene(cfg, env)
    few = {} if cfg.directions is None else {"directions": cfg.directions}
    start, goal = cfg.expert_data.pairs(env, cfg.pairs_per_env, cfg.scene["seed"], scene, **few)
    return scene, start, goal


def _reason(res: PlanResult) -> str:
    """The failure's kind, for the tally: the reason up to its first colon (the details after it
    differ from run to run), whole, never cut mid-word."""
    r = (res.reason or "failed").split(":")[0].strip()
    return r or "failed"


def _call_planner(planner, scene, s, g, n: int, rng) -> list[PlanResult]:
    """n runs on one pair; an exception counts as a failed run (reason names its type)."""
    many = getattr(planner, "plan_many", None)
    if callable(many):
        try:
            results = list(many(scene, s, g, n, rng))
        except Exception as exc:  # noqa: BLE001 - a planner crash is a counted failure, not a silent drop
            return [PlanResult(None, False, f"exception {type(exc).__name__}", info={"error": str(exc)})] * n
        if len(results) != n:
            raise RuntimeError(f"{type(planner).__name__}.plan_many returned {len(results)} results for "
                               f"n={n}")
        return results
    out = []
    for _ in range(n):
        try:
            out.append(planner.plan(scene, s, g, rng))
        except Exception as exc:  # noqa: BLE001
            out.append(PlanResult(None, False, f"exception {type(exc).__name__}", info={"error": str(exc)}))
    return out


def filter_runs(results: list[PlanResult], s, g, space: ExpertData,
                scene) -> tuple[list[np.ndarray], Counter]:
    """Keep the runs that pass ``valid`` (module docstring) -> (paths [(64,D)], failure reasons)."""
    fails: Counter = Counter()
    cands = []
    for res in results:
        if not res.success:
            fails[_reason(res)] += 1
            continue
        x = None if res.path is None else np.asarray(res.path, np.float64)
        if x is None or not space.check_states(x):
            fails["bad_output"] += 1
        elif np.abs(x[0] - s).max() > ENDPOINT_ATOL or np.abs(x[-1] - g).max() > ENDPOINT_ATOL:
            fails["endpoints"] += 1
        else:
            cands.append(np.ascontiguousarray(x))
    if not cands:
        return [], fails
    both = np.stack(cands + [c[::-1] for c in cands])
    c = space.clearance(both, scene)                                       # (2K,)
    k = len(cands)
    ok = (c[:k] >= 0) & (c[k:] >= 0)
    fails["dense_check"] += int((~ok).sum())
    return [c for c, o in zip(cands, ok) if o], +fails


def run_chunk(cfg_dict: dict, out: str, env: int, chunk: int, single_thread: bool = False) -> dict:
    """Plan the pairs of one chunk, write the chunk file atomically, return its statistics.

    Takes the config as a plain dict so it travels to process-pool and Ray workers unchanged.
    """
    t0 = time.perf_counter()
    if single_thread:
        import numba
        import torch
        numba.set_num_threads(1)
        torch.set_num_threads(1)
    cfg = GenerateConfig.from_dict(cfg_dict, source="worker config")
    planner = build_planner(cfg.planner)
    scene, starts, goals = env_scene_and_pairs(cfg, env)
    space, D = cfg.expert_data, cfg.expert_data.dim
    M = cfg.runs_per_pair
    rows = {k: [] for k in CHUNK_KEYS}
    fails: Counter = Counter()
    dropped, runs_ok, errors = [], 0, []
    for p in cfg.chunk_range(chunk):
        s, g = starts[p], goals[p]
        results = _call_planner(planner, scene, s, g, M, pair_rng(cfg.seed, env, p))
        errors += [r.info["error"] for r in results if "error" in (r.info or {})][:1]
        valid, f = filter_runs(results, s, g, space, scene)
        fails.update(f)
        runs_ok += len(valid)
        if len(valid) < cfg.min_valid_runs:
            dropped.append(p)
            continue
        fwd = np.stack([valid[j % len(valid)] for j in range(M)])          # (M, 64, D)
        for rev in ((False, True) if cfg.reversals else (False,)):
            rows["start"].append(g if rev else s)
            rows["goal"].append(s if rev else g)
            rows["paths"].append(fwd[:, ::-1] if rev else fwd)
            rows["n_valid"].append(len(valid))
            rows["pair_index"].append(p)
            rows["reversed"].append(rev)
    n_pairs = len(cfg.chunk_range(chunk))
    if n_pairs and all(k.startswith("exception") for k in fails) and sum(fails.values()) == n_pairs * M:
        # Every single run raised: that is a broken planner or config, not a planning failure.
        raise RuntimeError(f"planner raised on every run of env {env} chunk {chunk}: "
                           f"{errors[0] if errors else '?'}")
    arrays = {
        "start": np.asarray(rows["start"], np.float64).reshape(-1, D),
        "goal": np.asarray(rows["goal"], np.float64).reshape(-1, D),
        "paths": np.asarray(rows["paths"], np.float64).reshape(-1, M, N_WAYPOINTS, D),
        "n_valid": np.asarray(rows["n_valid"], np.int64),
        "pair_index": np.asarray(rows["pair_index"], np.int64),
        "reversed": np.asarray(rows["reversed"], bool),
    }
    pr = cfg.chunk_range(chunk)
    stats = {"env": int(env), "chunk": int(chunk), "config_hash": cfg.config_hash(), "pairs": n_pairs,
             "pair_range": [pr.start, pr.stop],
             "runs": n_pairs * M, "runs_ok": runs_ok, "failures": dict(sorted(fails.items())),
             "dropped_pairs": dropped, "first_error": errors[0] if errors else None,
             "seconds": time.perf_counter() - t0}
    arrays["meta"] = np.asarray(json.dumps(stats, sort_keys=True))
    path = chunk_path(out, env, chunk)
    atomic_write_bytes(path, lambda f: savez_deterministic(f, arrays))
    return stats | {"sha256": sha256_file(path)}      # what the generator records to trust it later


def load_chunk(path: Path, config_hash: str, pairs: range) -> tuple[dict, dict] | None:
    """(arrays, stats) of a finished chunk file, or None when absent, unreadable or stale.

    Stale: written under another config hash, or for other pairs (a rerun with another
    ``chunk_pairs`` numbers its chunks differently; such files are redone, never mixed in).
    """
    try:
        with np.load(path, allow_pickle=False) as z:
            d = {k: z[k] for k in z.files}
        stats = json.loads(str(d.pop("meta")))
    except (OSError, ValueError, KeyError, EOFError):
        return None
    except Exception:  # noqa: BLE001 - zipfile.BadZipFile and friends: recompute the chunk
        return None
    if (stats.get("config_hash") != config_hash or stats.get("pair_range") != [pairs.start, pairs.stop]
            or any(k not in d for k in CHUNK_KEYS)):
        return None
    return d, stats

"""The paper's metrics on a results mapping (Sec. 4.1; Table floors). Never conflate the first two.

    free       = 100 * mean over all Q*K samples of free[q, k]          (the headline rate)
    best_of_k  = 100 * mean over queries of max_k free[q, k]            (behind a collision check)
    clearance  = mean of clearance[q, k]; learned rows over all samples, classical rows over
                 the solved (verified free) samples only, as the caption of Table floors says
                 (which is why the straight line reads +0.055 while failing most problems)
    s/query    = mean of seconds[q]

Per-environment counts feed the bootstrap over environments (bootstrap.py).
"""
from __future__ import annotations

import numpy as np

from ..constants import N_WAYPOINTS, ROBOT_RADIUS, SPACING
from ..geometry.spaces import Euclidean3, StateSpace


def score_paths(paths, query_env, scene, spacing: float = SPACING, rho: float = ROBOT_RADIUS,
                space: StateSpace = Euclidean3()):
    """Dense clearance of paths (Q, K, 64, D) with query_env (Q,) into a batched scene -> (Q, K).

    The space's compiled (numba) check (``StateSpace.clearance``, D = ``space.dim``) on exactly
    the array it is given (cast to float64), so a later ``recheck`` from the stored samples
    reproduces it bit for bit.
    """
    P = np.asarray(paths)
    if P.ndim != 4 or P.shape[2:] != (N_WAYPOINTS, space.dim):
        raise ValueError(f"paths must be (Q, K, {N_WAYPOINTS}, {space.dim}), got {P.shape}")
    Q, K = P.shape[:2]
    env = np.repeat(np.asarray(query_env, np.int64), K)
    c = space.clearance(P.reshape(Q * K, N_WAYPOINTS, space.dim).astype(np.float64), env, scene,
                        spacing=spacing, rho=rho)
    return c.reshape(Q, K)


def free_rate(free) -> float:
    """Percent of all samples that are free."""
    f = np.asarray(free, bool)
    if f.size == 0:
        raise ValueError("free_rate of an empty results set")
    return 100.0 * float(f.mean())


def best_of_k(free) -> float:
    """Percent of queries (rows) with at least one free sample."""
    f = np.asarray(free, bool)
    if f.ndim != 2 or f.size == 0:
        raise ValueError(f"best_of_k takes free (Q, K) with Q, K > 0, got shape {f.shape}")
    return 100.0 * float(f.any(axis=1).mean())


def mean_clearance(clearance, free, over: str) -> float | None:
    """Mean clearance over 'all' samples or over 'solved' (free) ones; None when none solved."""
    c = np.asarray(clearance, np.float64)
    if over == "all":
        return float(c.mean())
    if over == "solved":
        m = np.asarray(free, bool)
        return float(c[m].mean()) if m.any() else None
    raise ValueError(f"over must be 'all' or 'solved', got {over!r}")


def per_env_counts(d) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(env_index (E,), free samples per env (E,), samples per env (E,)) of a results mapping."""
    free = np.asarray(d["free"], bool)
    qe = np.asarray(d["query_env"])
    E = len(d["env_index"])
    n_free = np.bincount(qe, weights=free.sum(1), minlength=E)
    n_all = np.bincount(qe, minlength=E) * free.shape[1]
    return np.asarray(d["env_index"]), n_free, n_all.astype(np.float64)


def per_env_best(d) -> tuple[np.ndarray, np.ndarray]:
    """(queries with a free sample per env (E,), queries per env (E,))."""
    any_free = np.asarray(d["free"], bool).any(1)
    qe = np.asarray(d["query_env"])
    E = len(d["env_index"])
    return np.bincount(qe, weights=any_free, minlength=E), np.bincount(qe, minlength=E).astype(np.float64)


def summarize(d) -> dict:
    """The metrics.json numbers of one results mapping (see the module docstring)."""
    kind = str(d.get("kind", "learned")) or "learned"
    over = "all" if kind == "learned" else "solved"
    free = np.asarray(d["free"], bool)
    Q, K = free.shape
    return {
        "planner_name": str(d.get("planner_name", "")),
        "kind": kind,
        "device": str(d.get("device", "")),
        "queries": int(Q), "samples_per_query": int(K), "environments": int(len(d["env_index"])),
        "free": free_rate(free),
        "best_of_k": best_of_k(free),
        "clearance": mean_clearance(d["clearance"], free, over),
        "clearance_over": over,
        "clearance_all": mean_clearance(d["clearance"], free, "all"),
        "solved": 100.0 * float(np.asarray(d.get("solved", free), bool).mean()),
        "seconds_per_query": float(np.mean(d["seconds"])),
        "state_space": str(d.get("state_space", "r3")) or "r3",
    }

"""Planners compared as planners, in one process with their queries interleaved, so that a
machine whose load drifts during the run bills the drift to every planner alike.

    runs = evaluate_interleaved({"hybrid": h, "rrt_connect": RRTConnect(), ...}, problems, scenes)
    rows = comparison_rows({name: per_query.records(d, infos) for name, (d, infos) in runs.items()})
    print(comparison_markdown(rows))

Query q is planned by every planner before query q + 1, the order of the planners rotating with
q; each planner's rng for q is seeded by (seed, q) exactly as in ``evaluate_classical``, so every
path is the one a separate ``evaluate --planner`` run produces (only the clock differs). With
``batch`` > 1 the hybrid samples a block of queries in one call (``Hybrid.plan_batch``): its
paths then depend on the block, and its seconds are its share of the block's batched call.
Per planner: success (% of queries whose returned path passes the dense check), median and mean
seconds per query, and over its solved queries the mean path length, clearance and roughness (docs/metrics.md)
(``planners.quality``); the hybrid's row adds the share of queries each stage solved.
"""

from __future__ import annotations

import numpy as np

from ..constants import N_WAYPOINTS
from .per_query import stage_summary
from .protocol import (
    _finish,
    _group_by_env,
    _progress,
    device_name,
    plan_queries_batched,
    plan_query,
    prepare,
    warm_up_planner,
)


def evaluate_interleaved(
    planners: dict, problems, scenes: dict, seed: int = 0, progress: bool = True, warmup: bool = True,
    space=None, batch: int = 1,
) -> dict:
    """-> {name: (results mapping, infos per query)}; one returned path per query and planner.
    Every planner plans in ``space`` (default: the first planner's, ``protocol.space_of``).

    batch > 1: the queries go in consecutive blocks of ``batch``; a planner with ``plan_batch``
    (the hybrid) plans a block in one call, its learned stage sampling the block's queries
    together, and is billed per query its share; the others plan the block's queries one by
    one. The planners' order rotates with the block. batch = 1 is one query at a time."""
    if not planners:
        raise ValueError("no planners to compare")
    if isinstance(batch, bool) or not isinstance(batch, (int, np.integer)) or batch < 1:
        raise ValueError(f"batch must be an integer >= 1, got {batch!r}")
    space = prepare(next(iter(planners.values())), problems, scenes, 1, space)
    names = list(planners)
    Q = len(problems)
    paths = {n: np.zeros((Q, 1, N_WAYPOINTS, space.dim)) for n in names}
    solved = {n: np.zeros((Q, 1), bool) for n in names}
    seconds = {n: np.zeros(Q) for n in names}
    infos = {n: [] for n in names}
    if warmup:
        for n in names:
            warm_up_planner(planners[n], scenes[problems[0].env_index], problems[0])
    bar = _progress(Q, "interleaved", progress)
    for b, lo in enumerate(range(0, Q, batch)):
        qs = range(lo, min(lo + batch, Q))
        for j in range(len(names)):
            n = names[(b + j) % len(names)]
            pl = planners[n]
            if batch > 1 and callable(getattr(pl, "plan_batch", None)):
                planned = plan_queries_batched(pl, scenes, [problems[q] for q in qs], seed, qs, space)
            else:
                planned = [plan_query(pl, scenes[problems[q].env_index], problems[q], 1, seed, q, space)
                           for q in qs]
            for q, (paths[n][q], solved[n][q], seconds[n][q], info) in zip(qs, planned):
                infos[n].append(info)
        bar.update(len(qs))
    bar.close()
    env_order, _ = _group_by_env(problems)
    env_pos = {e: i for i, e in enumerate(env_order)}
    how = ("one query at a time" if batch == 1
           else f"blocks of {batch} queries (the hybrid samples a block at once)")
    where = f"{device_name('cpu')}, {how}, interleaved with {', '.join(names)}"
    return {
        n: (
            _finish(
                problems, scenes, env_order, env_pos, paths[n], seconds[n], solved[n], n, "classical", where,
                space,
            ),
            infos[n],
        )
        for n in names
    }


def _mean(values) -> float | None:
    return float(np.mean(values)) if len(values) else None


def comparison_rows(runs: dict) -> list[dict]:
    """runs: {name: per-query records (per_query.records)} -> one summary dict per planner."""
    rows = []
    for name, recs in runs.items():
        ok = [r for r in recs if r["solved"]]
        sec = [r["seconds"] for r in recs]
        row = {
            "planner": name,
            "queries": len(recs),
            "success": 100.0 * len(ok) / len(recs),
            "median_seconds": float(np.median(sec)),
            "mean_seconds": float(np.mean(sec)),
            "length": _mean([r["length"] for r in ok]),
            "clearance": _mean([r["clearance"] for r in ok]),
            "roughness": _mean([r["roughness"] for r in ok]),
        }
        if recs and "stage" in recs[0]:
            row["stages"] = stage_summary(recs)
        rows.append(row)
    return rows


def comparison_markdown(rows: list[dict]) -> str:
    def f(v, fmt):
        return "-" if v is None else format(v, fmt)

    out = [
        "| planner | success % | median s/query | mean s/query | length (solved) | clearance (solved) "
        "| roughness (solved) | solved by stage (learned / repair / fallback) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        st = r.get("stages")
        share = (
            "-"
            if st is None
            else " / ".join(f"{st['share'].get(s, 0.0):.1f}%" for s in ("learned", "repair", "fallback"))
        )
        out.append(
            f"| {r['planner']} | {r['success']:.1f} | {r['median_seconds']:.4f} | {r['mean_seconds']:.4f} "
            f"| {f(r['length'], '.3f')} | {f(r['clearance'], '+.4f')} | {f(r['roughness'], '.5f')} "
            f"| {share} |"
        )
    return "\n".join(out)

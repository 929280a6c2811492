"""Per-query records of a planner run (one returned path per query), and the hybrid's stage shares.

    records(d, infos) -> [{query, env, pair, solved, seconds, length, clearance, roughness,
                           stage?, stage_seconds?, reason?}, ...]      (queries.json)
    stage_summary(records) -> {"share": {stage: % of queries}, "median_seconds": {stage: s}}

``d`` is a results mapping (results.py) and ``infos`` the ``PlanResult.info`` per query that
``evaluate_classical(..., infos=[])`` collects. Length, clearance and roughness are those of the
first sample of each query (``planners.quality`` on the space's path coordinates: the positions,
a pose's reference point, or the arm's joint angles;
clearance is the results file's dense one).
"""
from __future__ import annotations

import numpy as np

from ..planners.hybrid import STAGES
from ..planners.quality import path_length, path_roughness
from .results import path_coordinates


def records(d, infos=None) -> list[dict]:
    x = path_coordinates(np.asarray(d["samples"], np.float64)[:, 0], d)
    free = np.asarray(d["free"], bool)[:, 0]
    clearance = np.asarray(d["clearance"], np.float64)[:, 0]
    env = np.asarray(d["env_index"])[np.asarray(d["query_env"])]
    pair = np.asarray(d.get("pair_index", np.arange(len(x))))
    seconds = np.asarray(d["seconds"], np.float64)
    if infos is not None and len(infos) != len(x):
        raise ValueError(f"{len(infos)} infos for {len(x)} queries")
    length, smooth = path_length(x), path_roughness(x)
    out = []
    for q in range(len(x)):
        r = {"query": q, "env": int(env[q]), "pair": int(pair[q]), "solved": bool(free[q]),
             "seconds": float(seconds[q]), "length": float(length[q]), "clearance": float(clearance[q]),
             "roughness": float(smooth[q])}
        if infos is not None:
            info = infos[q]
            for k in ("stage", "stage_seconds", "learned_free", "repairs", "stalled", "polished"):
                if k in info:
                    r[k] = info[k]
            if info.get("reason"):
                r["reason"] = str(info["reason"])
        out.append(r)
    return out


def stage_summary(recs: list[dict]) -> dict:
    """Share of queries per stage (percent) and the median seconds of the queries each solved."""
    stages = [r.get("stage", "none") for r in recs]
    names = [s for s in STAGES if s in stages] + sorted(set(stages) - set(STAGES))
    n = len(recs)
    share = {s: 100.0 * stages.count(s) / n for s in names}
    med = {s: float(np.median([r["seconds"] for r, st in zip(recs, stages) if st == s])) for s in names}
    return {"share": share, "median_seconds": med, "queries": n}


def add_query_records(metrics: dict, d, infos) -> list[dict]:
    """The per-query records (evaluate writes them to queries.json); when the infos carry
    stages, metrics["stages"] gets the hybrid's summary (kept in metrics.json)."""
    recs = records(d, infos)
    if recs and "stage" in recs[0]:
        metrics["stages"] = stage_summary(recs)
    return recs

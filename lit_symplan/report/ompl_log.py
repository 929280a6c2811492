"""OMPL's benchmark log format for any set of results files, learned and classical.

One experiment (the problems every file shares), one planner entry per results file, one run per
query. OMPL's own reader (``ompl.tools.readBenchmarkLog``, also the ``ompl_benchmark_statistics``
script) turns the log into the SQLite database that Planner Arena opens.

Per run (columns of the database's ``runs`` table; OMPL's own names where OMPL has one):

    time REAL                  seconds to the answer: a classical planner's planning time, one
                               query at a time; a learned planner's K samples plus the dense check
                               of them, where the sampling time is measured per environment (all
                               of its queries in one batched call) and divided evenly among its
                               queries (docs/metrics.md, "seconds")
    sampling time REAL         learned: the K samples alone (classical: the planning time)
    check time REAL            learned: the dense check of the K samples (metrics.json's
                               check_seconds_per_query, an average; classical: 0, the planner checks
                               as it plans)
    solved BOOLEAN             a free path was returned: a learned planner returns one of its free
                               samples (behind the collision check), a classical one its own path
    solution length REAL       polyline length of the returned path (NULL when unsolved); for
                               poses, of the body's reference point, as smoothness below
    solution clearance REAL    min over the densely resampled path of sdf - rho (NULL when unsolved)
    solution smoothness REAL   OMPL's smoothness of the returned waypoints (NULL when unsolved):
                               sum over interior waypoints of (2 theta / (a + b))^2, theta the turning
                               angle between segments of lengths a and b (0 for a straight line)
    samples INTEGER, free samples INTEGER, environment INTEGER, pair INTEGER

``pick`` chooses which free sample a learned planner returns: "shortest" (the default) or
"clearance" (the largest). A classical run has one sample per query; with several (``evaluate
--samples K``) it is treated as a learned one would be.
"""
from __future__ import annotations

import math
import socket
from datetime import datetime
from pathlib import Path

import numpy as np

from ..eval.results import positions
from ..planners.quality import path_length

PICKS = ("shortest", "clearance")
RUN_PROPERTIES = (("time", "REAL"), ("sampling time", "REAL"), ("check time", "REAL"),
                  ("solved", "BOOLEAN"), ("solution length", "REAL"), ("solution clearance", "REAL"),
                  ("solution smoothness", "REAL"), ("samples", "INTEGER"), ("free samples", "INTEGER"),
                  ("environment", "INTEGER"), ("pair", "INTEGER"))


def smoothness(paths) -> np.ndarray:
    """(..., N, 3) -> (...) OMPL's path smoothness: for each interior waypoint with incoming and
    outgoing segments of lengths a, b and chord c between its neighbours, the turning angle
    theta = pi - acos((a^2 + b^2 - c^2) / (2ab)) adds (2 theta / (a + b))^2; a triple whose
    cosine is not strictly inside (-1, 1) (straight, or a zero-length segment) adds nothing."""
    x = np.asarray(paths, np.float64)
    a = np.linalg.norm(x[..., 1:-1, :] - x[..., :-2, :], axis=-1)
    b = np.linalg.norm(x[..., 2:, :] - x[..., 1:-1, :], axis=-1)
    c = np.linalg.norm(x[..., 2:, :] - x[..., :-2, :], axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        cos = (a * a + b * b - c * c) / (2.0 * a * b)
        ok = np.isfinite(cos) & (cos > -1.0) & (cos < 1.0)
        theta = math.pi - np.arccos(np.where(ok, cos, 0.0))
        k = 2.0 * theta / (a + b)
    return np.where(ok, k * k, 0.0).sum(-1)


def chosen_samples(d, pick: str = "shortest") -> np.ndarray:
    """(Q,) index of the sample each query returns: its free sample with the shortest path (or the
    largest clearance); -1 when none is free."""
    if pick not in PICKS:
        raise ValueError(f"pick must be one of {PICKS}, got {pick!r}")
    free = np.asarray(d["free"], bool)
    clearance = np.asarray(d["clearance"], np.float64)
    score = path_length(positions(d["samples"], d)) if pick == "shortest" else -clearance
    score = np.where(free, score, np.inf)
    return np.where(free.any(1), score.argmin(1), -1)


def planner_runs(d, metrics: dict, pick: str = "shortest") -> list[list]:
    """One row of RUN_PROPERTIES per query of one results mapping."""
    free = np.asarray(d["free"], bool)
    Q, K = free.shape
    idx = chosen_samples(d, pick)
    q = np.arange(Q)
    sel = positions(np.asarray(d["samples"], np.float64)[q, np.maximum(idx, 0)], d)
    length, smooth = path_length(sel), smoothness(sel)
    clearance = np.asarray(d["clearance"], np.float64)[q, np.maximum(idx, 0)]
    sampling = np.asarray(d["seconds"], np.float64)
    learned = str(d.get("kind") or metrics.get("kind")) != "classical"
    check = float(metrics.get("check_seconds_per_query") or 0.0) if learned else 0.0
    env = np.asarray(d["env_index"])[np.asarray(d["query_env"])]
    pair = np.asarray(d.get("pair_index", np.arange(Q)))
    rows = []
    for i in range(Q):
        solved = bool(idx[i] >= 0)
        rows.append([sampling[i] + check, sampling[i], check, int(solved),
                     length[i] if solved else math.nan, clearance[i] if solved else math.nan,
                     smooth[i] if solved else math.nan, K, int(free[i].sum()), int(env[i]), int(pair[i])])
    return rows


def _value(v) -> str:
    if isinstance(v, (bool, np.bool_)):
        return str(int(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    v = float(v)
    return "nan" if not math.isfinite(v) else repr(v)


def _one_line(text) -> str:
    return " ".join(str(text).split())


def planner_names(entries: list[dict]) -> list[str]:
    """A unique planner name per results file: its cell, with the folder when cells repeat."""
    cells = [str(m.get("cell") or m.get("planner_name") or "planner").replace(" ", "_") for m in entries]
    names = []
    for cell, m in zip(cells, entries):
        name = cell if cells.count(cell) == 1 else f"{cell}@{Path(str(m.get('dir', ''))).resolve().name}"
        while name in names:
            name += "'"
        names.append(name)
    return names


DEFAULT_EXPERIMENT = "pointmass3d_heldout"


def check_experiment_name(name: str) -> str:
    """OMPL's reader keeps only the last word of the experiment line: one word, no whitespace."""
    if not name or len(str(name).split()) != 1:
        raise ValueError(f"experiment name must be one word without spaces (OMPL's reader keeps only the "
                         f"last word), got {name!r}")
    return str(name)


def benchmark_log(entries: list[tuple[dict, dict]], experiment: str = DEFAULT_EXPERIMENT,
                  pick: str = "shortest", time_limit: float = 0.0, date: str | None = None,
                  hostname: str | None = None) -> str:
    """The log text for [(results mapping, metrics.json record), ...], all on the same problems."""
    from .. import __version__
    from ..eval.bootstrap import same_problems
    if not entries:
        raise ValueError("export-ompl needs at least one results file")
    experiment = check_experiment_name(experiment)
    first, first_m = entries[0]
    for d, m in entries[1:]:
        try:
            same_problems(first, d)
        except ValueError as exc:
            raise ValueError(f"{m.get('dir')} and {first_m.get('dir')} are not one experiment: "
                             f"{exc}") from None
    names = planner_names([m for _, m in entries])
    runs = [planner_runs(d, m, pick) for d, m in entries]
    Q = np.shape(first["free"])[0]
    envs = np.asarray(first["env_index"]).tolist()
    seeds = {(m.get("config") or {}).get("seed") for _, m in entries}
    seed = seeds.pop() if len(seeds) == 1 and None not in seeds else 0
    devices = sorted({_one_line(d.get("device") or m.get("device") or "?") for d, m in entries})
    total = float(sum(r[0] for rs in runs for r in rs))
    lines = [f"lit_symplan version {__version__}",
             f"Experiment {experiment}",
             "0 experiment properties",
             f"Running on {_one_line(hostname or socket.gethostname())}",
             f"Starting at {date or datetime.now().strftime('%Y-%m-%d %H:%M:%S')}",
             "<<<|",
             f"PointMass3D held-out protocol: {Q} queries over {len(envs)} environments "
             f"({min(envs)}..{max(envs)}), problems_hash {first_m.get('problems_hash', '?')}.",
             "One run per query; a learned planner returns its "
             + ("shortest" if pick == "shortest" else "largest-clearance")
             + " free sample (dense check, spacing 0.01).",
             "|>>>",
             "<<<|", *devices, "|>>>",
             f"{int(seed)} is the random seed",
             f"{float(time_limit)!r} seconds per run",
             "0 MB per run",
             f"{Q} runs per planner",
             f"{total!r} seconds spent to collect the data",
             "0 enum types",
             f"{len(entries)} planners"]
    for name, (d, m), rows in zip(names, entries, runs):
        cfg = m.get("config") or {}
        common = {"kind": d.get("kind") or m.get("kind"), "samples_per_query": np.shape(d["free"])[1],
                  "steps": cfg.get("steps") if (d.get("kind") or m.get("kind")) == "learned" else None,
                  "precision": cfg.get("precision"), "device": d.get("device") or m.get("device"),
                  "source": m.get("dir"), "results_sha256": m.get("results_sha256"),
                  "state space": d.get("state_space")}
        common = {k: _one_line(v) for k, v in common.items() if v not in (None, "")}
        lines += [name, f"{len(common)} common properties"]
        lines += [f"{k} = {v}" for k, v in common.items()]
        lines.append(f"{len(RUN_PROPERTIES)} properties for each run")
        lines += [f"{n} {t}" for n, t in RUN_PROPERTIES]
        lines.append(f"{len(rows)} runs")
        lines += ["".join(f"{_value(v)}; " for v in r) for r in rows]
        lines.append(".")
    return "\n".join(lines) + "\n"


def load_entries(paths) -> list[tuple[dict, dict]]:
    """(results, metrics) of each `evaluate --out` directory, checked as `report` checks them."""
    from ..eval.results import load_results
    from ..eval.runs import load_run
    out = []
    for p in paths:
        p = Path(p)
        run_dir = p.parent if p.name in ("results.npz", "metrics.json") else p
        m = load_run(run_dir)
        if not (run_dir / "results.npz").exists():
            raise FileNotFoundError(f"{run_dir}: no results.npz (export-ompl needs the per-query results)")
        out.append((load_results(run_dir), m))
    spaces = sorted({d["state_space"] for d, _ in out})
    if len(spaces) > 1:
        raise ValueError(f"the results plan in different state spaces {spaces}: one experiment holds "
                         f"one robot's problems")
    return out


def data_date(paths) -> str:
    """The newest metrics.json's modification time: when the data were collected, not exported."""
    newest = max(Path(p if Path(p).is_dir() else Path(p).parent).joinpath("metrics.json").stat().st_mtime
                 for p in paths)
    return datetime.fromtimestamp(newest).strftime("%Y-%m-%d %H:%M:%S")


def write_database(log_path, db_path) -> Path:
    """OMPL's reader on the log (or a list of logs, one experiment each) -> a fresh SQLite
    database (written beside, then renamed), with OMPL's best-planner views."""
    import contextlib
    import io
    import os

    from ompl.tools import computeViews, readBenchmarkLog
    db_path = Path(db_path)
    tmp = db_path.with_name(f".{db_path.name}.tmp")
    tmp.unlink(missing_ok=True)
    try:
        with contextlib.redirect_stdout(io.StringIO()):      # the reader prints a line per planner
            logs = [log_path] if isinstance(log_path, (str, Path)) else list(log_path)
            readBenchmarkLog(str(tmp), [str(p) for p in logs], False)
            computeViews(str(tmp), False)
        os.replace(tmp, db_path)
    finally:
        tmp.unlink(missing_ok=True)
    return db_path

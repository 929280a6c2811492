"""The compute-matched curves of a set of runs, each point with its paired-bootstrap band.

Three views of the same runs (``collect_curves``), learned cells beside classical planners:

    best_of_n   success (%) against N, the samples drawn per query: exact best-of-N from the K
                stored samples (best_of_n.py); a classical planner with one run per query is one
                value, drawn as a level line across N
    nfe         free rate (%) of the samples against network evaluations per sample, one point
                per step count of ``evaluate --steps 1,2,4,...`` (metrics.json's nfe_curve; a run
                without it is its one point); classical planners as level lines (no network)
    seconds     success (%) against wall-clock seconds per query: a learned point is its K
                samples plus the dense check of them (``check_seconds_per_query``), one per
                step count; a classical point is its planning time

Bands: one set of environment resamples (bootstrap.bootstrap_rates over the E environments,
``n_boot`` replicates, one seed) is shared by every point of every curve, so the bands are
paired: where two bands separate, so does the paired difference. Runs on other problems than
the first run's are left out of the curves and named in ``skipped``. Wall-clock seconds are
recorded numbers, never bootstrapped.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .best_of_n import per_env_best_of_n
from .bootstrap import N_BOOT, bootstrap_rates, same_problems
from .metrics import per_env_best, per_env_counts


@dataclass
class Curve:
    label: str
    kind: str                       # "learned" | "classical" | "floor"
    x: np.ndarray                   # N, NFE per sample, or seconds per query
    y: np.ndarray                   # percent
    lo: np.ndarray                  # 2.5 / 97.5 percentiles of the shared bootstrap
    hi: np.ndarray
    notes: dict = field(default_factory=dict)


@dataclass
class Curves:
    best_of_n: list = field(default_factory=list)
    nfe: list = field(default_factory=list)
    seconds: list = field(default_factory=list)
    skipped: list = field(default_factory=list)      # (dir, reason)
    environments: int = 0
    n_boot: int = 0


def _band(num, den, idx):
    r = bootstrap_rates(num, den, idx=idx)
    lo, hi = np.percentile(r, [2.5, 97.5])
    return float(lo), float(hi)


def _label(m: dict) -> str:
    cell = str(m.get("cell") or m.get("planner_name") or "?")
    name = Path(str(m.get("dir", ""))).name
    return cell if not name or name == cell else f"{cell} [{name}]"


def _steps_points(m: dict) -> list[tuple[dict, Path]]:
    """(point, its run folder) for each step count of a learned run; one point without nfe_curve."""
    run_dir = Path(m["dir"])
    curve = m.get("nfe_curve")
    if not curve:
        steps = (m.get("config") or {}).get("steps")
        return [({"steps": steps, "nfe_per_sample": m.get("nfe_per_sample", steps), "free": m["free"],
                  "best_of_k": m["best_of_k"], "seconds_per_query": m["seconds_per_query"],
                  "check_seconds_per_query": m.get("check_seconds_per_query")}, run_dir)]
    return [(p, run_dir / p["dir"]) for p in sorted(curve, key=lambda p: p["steps"])]


def _load_point(folder: Path):
    """The results of one nfe_curve point, checked as any run is (runs.load_run: the sha256 its
    metrics.json names, the benchmark's constants, scenes and queries)."""
    from .results import load_results
    from .runs import load_run
    load_run(folder)
    return load_results(folder)


def collect_curves(runs: list[dict], n_boot: int = N_BOOT, seed: int = 0) -> Curves:
    """The three views of ``runs`` (metrics records with ``dir``, as runs.load_run returns)."""
    from .results import load_results
    out = Curves(n_boot=n_boot)
    ref, idx = None, None
    for m in runs:
        run_dir = Path(str(m.get("dir", "")))
        if not (run_dir / "results.npz").exists():
            out.skipped.append((str(run_dir), "no results.npz"))
            continue
        d = load_results(run_dir)
        if ref is None:
            ref = d
            E = len(d["env_index"])        # one environment: the band collapses onto the point
            out.environments = E
            idx = np.random.default_rng(seed).integers(0, E, size=(n_boot, E))
        else:
            try:
                same_problems(ref, d)
            except ValueError as exc:
                out.skipped.append((str(run_dir), f"other problems than {runs[0].get('dir')}: {exc}"))
                continue
        kind = str(d.get("kind") or m.get("kind") or "learned")
        label = _label(m)
        num, den = per_env_best_of_n(d)
        K = num.shape[0]
        bands = [_band(num[n], den, idx) for n in range(K)]
        out.best_of_n.append(Curve(label, kind, np.arange(1, K + 1), 100 * num.sum(1) / den.sum(),
                                   np.array([b[0] for b in bands]), np.array([b[1] for b in bands])))
        if kind != "learned":
            _, fnum, fden = per_env_counts(d)
            lo, hi = _band(fnum, fden, idx)
            out.nfe.append(Curve(label, kind, np.array([np.nan]), np.array([100 * fnum.sum() / fden.sum()]),
                                 np.array([lo]), np.array([hi])))
            bnum, bden = per_env_best(d)
            lo, hi = _band(bnum, bden, idx)
            out.seconds.append(Curve(label, kind, np.array([m["seconds_per_query"]]),
                                     np.array([100 * bnum.sum() / bden.sum()]),
                                     np.array([lo]), np.array([hi])))
            continue
        xs, fr, flo, fhi, secs, sr, slo, shi, steps = [], [], [], [], [], [], [], [], []
        for p, folder in _steps_points(m):
            dp = d if folder.resolve() == run_dir.resolve() else _load_point(folder)
            same_problems(ref, dp)
            _, fnum, fden = per_env_counts(dp)
            bnum, bden = per_env_best(dp)
            xs.append(p.get("nfe_per_sample", p["steps"]))
            steps.append(p["steps"])
            fr.append(100 * fnum.sum() / fden.sum())
            lo, hi = _band(fnum, fden, idx)
            flo.append(lo)
            fhi.append(hi)
            secs.append(p["seconds_per_query"] + (p.get("check_seconds_per_query") or 0.0))
            sr.append(100 * bnum.sum() / bden.sum())
            lo, hi = _band(bnum, bden, idx)
            slo.append(lo)
            shi.append(hi)
        out.nfe.append(Curve(label, kind, np.array(xs, float), np.array(fr), np.array(flo), np.array(fhi),
                             {"steps": steps}))
        out.seconds.append(Curve(label, kind, np.array(secs), np.array(sr), np.array(slo), np.array(shi),
                                 {"steps": steps, "samples": K}))
    return out

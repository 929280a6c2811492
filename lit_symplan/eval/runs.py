"""Reading evaluated runs back: result directories -> metrics records grouped by paper cell.

A run is a directory written by ``evaluate --out DIR`` (metrics.json, results.npz; ``load_run``
refuses a results.npz that is not the one metrics.json names or fails ``check_benchmark``). Its cell is
``metrics["cell"]`` (the paper's cell name, e.g. "reduced", "world_local", "rrt_connect"); runs
of one cell are seeds of one configuration and aggregate to mean +/- SE (bootstrap.across_seeds).
Training metadata used by the figures: ``tags.train_envs`` (training environments) and the
run's epochs (``tags.epochs``, else the checkpoint's ``epoch + 1``); a held-out curve from
training is ``metrics["history"]`` = [{"epoch", "free", "best_of_k"}, ...].
"""
from __future__ import annotations

import json
from pathlib import Path

from .bootstrap import across_seeds


def load_run(path) -> dict:
    """metrics.json of a run directory (or the file itself), with ``dir`` added."""
    p = Path(path)
    f = p / "metrics.json" if p.is_dir() else p
    if not f.exists():
        raise FileNotFoundError(f"no metrics.json in {path} (is it an `evaluate --out` directory?)")
    try:
        m = json.loads(f.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{f} is not valid JSON ({exc})") from None
    for k in ("free", "best_of_k"):
        if k not in m:
            raise ValueError(f"{f} has no {k!r}: not a metrics.json written by evaluate")
    check_run_results(f.parent, m)
    m["dir"] = str(f.parent)
    return m


def check_run_results(run_dir: Path, m: dict) -> None:
    """The results.npz beside a metrics.json is the one it was written with (``results_sha256``)
    and passes ``check_benchmark``; a metrics.json that names results needs them present."""
    from ..data.manifest import sha256_file
    from .results import load_benchmark_results
    res, want = Path(run_dir) / "results.npz", m.get("results_sha256")
    if want is None and not res.exists():
        return
    if not res.exists():
        raise FileNotFoundError(f"{run_dir}: metrics.json was written with a results.npz that is missing")
    if want is not None and sha256_file(res) != want:
        raise ValueError(f"{run_dir}: results.npz is not the file metrics.json was written with (sha256 "
                         "differs)")
    load_benchmark_results(res)


def on_heldout_problems(m: dict) -> bool:
    """True if a run's problems are the held-out protocol's kind: held-out environments
    (250..299, never trained on) and held-out-stream pairs. A run on seen environments
    (``config.scenes == "seen"``, e.g. ``evaluate --envs 0-49 --seen-envs``) or on training pairs
    (``--training-pairs``) is not a held-out number, nor is one whose envs do not parse."""
    from ..benchmark import parse_env_range
    from ..constants import HELDOUT_ENVS
    cfg = m.get("config") or {}
    if cfg.get("scenes") == "seen" or cfg.get("pairs_from") == "training":
        return False
    try:
        envs = set(parse_env_range(str(cfg.get("envs", "250-299"))))
    except ValueError:
        return False
    return envs <= set(HELDOUT_ENVS)


def run_cell(m: dict) -> str:
    return str(m.get("cell") or m.get("planner_name") or "?")


def run_epochs(m: dict) -> int | None:
    tags = m.get("tags") or {}
    if "epochs" in tags:
        return int(tags["epochs"])
    return int(m["epoch"]) + 1 if "epoch" in m else None


def group(runs: list[dict], key=run_cell) -> dict:
    out: dict = {}
    for m in runs:
        out.setdefault(key(m), []).append(m)
    return out


def cell_stat(runs: list[dict], metric: str = "free") -> dict | None:
    """mean +/- SE across the runs of one cell (None when there are none)."""
    vals = [m[metric] for m in runs if m.get(metric) is not None]
    return across_seeds(vals) if vals else None

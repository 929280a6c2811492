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

# numbers report and compare print, recomputed from results.npz (metrics.summarize)
RECOMPUTED = ("queries", "samples_per_query", "environments", "free", "best_of_k", "clearance",
              "clearance_all", "solved", "seconds_per_query", "kind", "planner_name")


def load_run(path, check_checkpoint: bool = True) -> dict:
    """A run directory's record for the tables: metrics.json's diagnostics with every number
    that results.npz holds recomputed from it, the file passing ``evaluate --recheck``'s checks
    (``results.require_consistent``), and ``provenance`` verified against the file (and its
    checkpoint when on disk). metrics.json is a cache: a number it states that the results
    do not give, a cell or a configuration its provenance does not say, is refused with a
    one-line ValueError, as is a run without results.npz or without provenance."""
    from .metrics import summarize
    from .provenance import problems_kind, verify
    from .results import load_benchmark_results, require_consistent
    p = Path(path)
    f = p / "metrics.json" if p.is_dir() else p
    if not f.exists():
        raise FileNotFoundError(f"no metrics.json in {path} (is it an `evaluate --out` directory?)")
    try:
        m = json.loads(f.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{f} is not valid JSON ({exc})") from None
    if not isinstance(m, dict) or "free" not in m:
        raise ValueError(f"{f} has no 'free': not a metrics.json written by evaluate")
    run_dir = f.parent
    if not (run_dir / "results.npz").exists():
        raise FileNotFoundError(f"{run_dir}: no results.npz beside metrics.json (the tables are "
                                f"computed from it, never from metrics.json alone)")
    check_run_results(run_dir, m)
    d = load_benchmark_results(run_dir / "results.npz")
    require_consistent(d, str(run_dir / "results.npz"))      # what evaluate --recheck checks
    prov = verify(d, name=str(run_dir / "results.npz"), check_checkpoint=check_checkpoint)
    fresh = summarize(d)
    for k in RECOMPUTED:
        a, b = m.get(k), fresh.get(k)
        same = a == b or (isinstance(a, (int, float)) and isinstance(b, (int, float))
                          and abs(a - b) <= 1e-9 * max(1.0, abs(b)))
        if not same:
            raise ValueError(f"{f}: {k} {a!r} is not what its results.npz gives ({b!r}): metrics.json was "
                             f"edited or is stale; rerun evaluate")
    cfg = m.get("config") or {}
    if cfg and problems_kind(cfg) != prov["protocol"]["problems"]:
        raise ValueError(f"{f}: config says the problems are {problems_kind(cfg)!r}, its results' "
                         f"provenance says {prov['protocol']['problems']!r}")
    if m.get("cell") != prov["planner"]["cell"]:
        raise ValueError(f"{f}: cell {m.get('cell')!r} is not its results' provenance cell "
                         f"{prov['planner']['cell']!r}")
    tagged = (m.get("tags") or {}).get("train_envs")
    trained = (prov.get("training") or {}).get("train_envs")
    if tagged is not None and trained is not None and int(tagged) != int(trained):
        raise ValueError(f"{f}: tagged train_envs={tagged}, but its checkpoint trained on {trained}")
    m.update(fresh)
    m["provenance"] = prov
    m["dir"] = str(run_dir)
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
    if m.get("provenance"):
        return m["provenance"]["protocol"]["problems"] == "heldout"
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
    """Epochs trained: the checkpoint's (provenance), else a tag, else metrics.json's epoch + 1."""
    tr = (m.get("provenance") or {}).get("training") or {}
    if tr.get("epochs") is not None:
        return int(tr["epochs"])
    tags = m.get("tags") or {}
    if "epochs" in tags:
        return int(tags["epochs"])
    return int(m["epoch"]) + 1 if "epoch" in m else None


def train_envs_of(m: dict):
    """Training environments: the checkpoint's (provenance); a tag only for runs without one."""
    tr = (m.get("provenance") or {}).get("training") or {}
    if tr.get("train_envs") is not None:
        return tr["train_envs"]
    return (m.get("tags") or {}).get("train_envs")


def data_variant_of(m: dict) -> str | None:
    """The training data's variant of a run (``provenance.data_variant``: 'directions=1', ...),
    None for the ordinary data or a planner without training: the report places such runs apart."""
    from .provenance import data_variant
    return data_variant(m.get("provenance") or {})


def group(runs: list[dict], key=run_cell) -> dict:
    out: dict = {}
    for m in runs:
        out.setdefault(key(m), []).append(m)
    return out


def cell_stat(runs: list[dict], metric: str = "free") -> dict | None:
    """mean +/- SE across the runs of one cell (None when there are none)."""
    vals = [m[metric] for m in runs if m.get(metric) is not None]
    return across_seeds(vals) if vals else None

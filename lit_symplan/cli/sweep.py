"""`python -m lit_symplan sweep --grid configs/grids/<name>.yaml [--seeds 3] [--parallel N] [--backend ray]`

Runs a grid of cells x seeds: for each run, `fit` (LightningCLI) then `evaluate` on the
held-out problems, each as its own process, so one failing run never takes the others down.
A run whose evaluations all have their metrics.json is skipped (and kept in the summary), and a
fit stopped part-way goes on from its last.ckpt (`fit --ckpt_path last`), so a killed sweep
resumes where it stopped.
Each fit is named for W&B as fit names itself, `<cell>-<scale>-s<seed>` and grouped by cell,
with a varied axis inside the cell (`world-train_envs20-cpu-s0`, group `world-train_envs20`).
Seeds are the same list for every cell, which is what makes within-seed differences
(the paper's seed-matched numbers) possible. Locally runs go one after another or N at a time
(a process pool); `--backend ray` dispatches each run as a Ray task (`ray.init(address=...)`),
the engine for users with a cluster. Every file a sweep writes lies under its grid's `out` (no
--out flag: each grid names its own root, and several grids share one pool). Grid file keys:

    name: cpu_frames                      # results go to <out>/<cell>/seed<k>/
    out: runs/cpu_frames
    scale: configs/scale/cpu.yaml         # composed after each cell file
    cells: [world, reduced]               # names under configs/cells/ (rigid/... allowed)
    seeds: [0, 1, 2]                      # or --seeds N for 0..N-1
    fit_args: ["--trainer.max_epochs=20"] # extra LightningCLI arguments, same for every cell;
                                          # "{run_dir}" is replaced by the run's directory
    cell_args:                            # optional: more arguments for one cell, after fit_args
      reduced_so2: ["--model.compile=false"]   # (so they win; here: a trunk compile does not cover)
    evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8}
    vary:                                 # optional axes, crossed; each value is its own run in
      train_envs:                         # <out>/<cell>-train_envs<value>/seed<k>/, its evaluation
        arg: --data.train_envs            # tagged train_envs=<value> (the scaling grid)
        values: [20, 60, 125, 240]
    checkpoint: best                      # which checkpoint is evaluated: best (validation loss,
                                          # the default) or last (the final state; for runs whose
                                          # validation scenes are not what they are judged on)
    extra_evaluations:                    # optional: more evaluations of each run's checkpoint,
      clutter8: {clutter: 8, no-residual: true}   # in <run>/eval_<name>/ (keys override `evaluate`;
                                                  # true is a bare flag)
"""
from __future__ import annotations

import argparse
import itertools
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

from ..class_paths import check_yaml_file

GRID_KEYS = {"name", "out", "scale", "cells", "seeds", "fit_args", "evaluate", "threads_per_run", "vary",
             "extra_evaluations", "checkpoint", "cell_args"}
CHECKPOINTS = ("best", "last")


@dataclass
class Run:
    cell: str
    seed: int
    run_dir: Path
    fit_cmd: list
    evals: dict          # output folder name under run_dir ("eval", "eval_<name>") -> evaluate command
    env: dict = field(default_factory=dict)
    checkpoint: str = "best"

    def eval_done(self, name: str) -> bool:
        return (self.run_dir / name / "metrics.json").exists()

    @property
    def done(self) -> bool:
        return all(self.eval_done(n) for n in self.evals)


def load_grid(path: str, seeds: int | None = None) -> dict:
    from ..data.config import read_mapping
    from ..presets import find_config, packaged_preset
    p = find_config(path)
    grid = read_mapping(p, GRID_KEYS, ("cells", "out"), what="grid")
    if seeds is not None:
        if seeds < 1:
            raise ValueError(f"--seeds must be >= 1, got {seeds}")
        grid["seeds"] = list(range(seeds))
    grid.setdefault("seeds", [0])
    _check_names(grid, p)
    for c in grid["cells"]:      # each fit finds configs/cells/<cell>.yaml here or among the presets
        cell_cfg = f"configs/cells/{c}.yaml"
        if not Path(cell_cfg).is_file() and packaged_preset(cell_cfg) is None:
            raise ValueError(f"grid {p}: cell {c!r} has no config {cell_cfg}")
        check_yaml_file(find_config(cell_cfg), f"grid {p}: cell {c}")
    if grid.get("scale") and not Path(grid["scale"]).is_file() and packaged_preset(grid["scale"]) is None:
        raise ValueError(f"grid {p}: scale file {grid['scale']} does not exist")
    if grid.get("scale"):
        check_yaml_file(find_config(grid["scale"]), f"grid {p}: scale")
    for name, axis in (grid.get("vary") or {}).items():
        if not isinstance(axis, dict) or set(axis) != {"arg", "values"} or not axis["values"]:
            raise ValueError(f"grid {p}: vary.{name} must be {{arg: --some.key, values: [v1, ...]}}, got "
                             f"{axis!r}")
        if not str(axis["arg"]).startswith("--"):
            raise ValueError(f"grid {p}: vary.{name}.arg must be a command-line argument such as "
                             f"--data.train_envs, got {axis['arg']!r}")
    for cell, args in (grid.get("cell_args") or {}).items():
        if cell not in grid["cells"]:
            raise ValueError(f"grid {p}: cell_args names {cell!r}, which is not one of its cells "
                             f"{grid['cells']}")
        if not isinstance(args, list) or not all(isinstance(a, str) and a.startswith("--") for a in args):
            raise ValueError(f"grid {p}: cell_args.{cell} must be a list of arguments such as "
                             f"--model.compile=false, got {args!r}")
    if grid.setdefault("checkpoint", "best") not in CHECKPOINTS:
        raise ValueError(f"grid {p}: checkpoint must be one of {CHECKPOINTS}, got {grid['checkpoint']!r}")
    for name, over in (grid.get("extra_evaluations") or {}).items():
        if not isinstance(over, dict):
            raise ValueError(f"grid {p}: extra_evaluations.{name} must be a mapping of evaluate options, got "
                             f"{over!r}")
    _check_fit_arguments(grid, p)
    return grid


def _check_names(grid: dict, p) -> None:
    """Every name a grid turns into a path under its ``out`` is a plain name (``data.paths``)."""
    from ..data.paths import plain_name, relative_parts
    if not isinstance(grid["cells"], list) or not grid["cells"]:
        raise ValueError(f"grid {p}: cells must be a non-empty list of cell names, got {grid['cells']!r}")
    if not isinstance(grid["out"], str) or not grid["out"]:
        raise ValueError(f"grid {p}: out must be a directory path, got {grid['out']!r}")
    if "name" in grid:
        plain_name(grid["name"], f"grid {p}: name")
    for c in grid["cells"]:
        relative_parts(c, f"grid {p}: cell")
    seeds = grid["seeds"]
    if not isinstance(seeds, list) or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0
                                              for s in seeds) or len(set(seeds)) != len(seeds):
        raise ValueError(f"grid {p}: seeds must be a list of distinct integers >= 0, got {seeds!r}")
    for name, axis in (grid.get("vary") or {}).items():
        if not str(name).isidentifier():
            raise ValueError(f"grid {p}: vary axis name {name!r} must be an identifier such as train_envs")
        for v in (axis.get("values") or []) if isinstance(axis, dict) else []:
            plain_name(v, f"grid {p}: vary.{name} value")
    for name in grid.get("extra_evaluations") or {}:
        plain_name(f"eval_{name}", f"grid {p}: extra_evaluations name")


def _check_fit_arguments(grid: dict, p) -> None:
    """Every class a grid's fit arguments name (fit_args, cell_args, vary values) is held to the
    allow-list (``lit_symplan.class_paths``) before any fit imports it."""
    from ..class_paths import check_argument_value
    args = [str(a) for a in grid.get("fit_args") or []]
    args += [str(a) for v in (grid.get("cell_args") or {}).values() if isinstance(v, list) for a in v]
    args += [f"{axis['arg']}={v}" for axis in (grid.get("vary") or {}).values() for v in axis["values"]]
    for a in args:
        key, _, value = a.partition("=")
        if value:
            check_argument_value(key, value, f"grid {p}")


def _variants(grid: dict) -> list[tuple[str, list, dict]]:
    """(run-dir suffix, extra fit args, evaluation tags) for each point of the crossed `vary` axes."""
    axes = list((grid.get("vary") or {}).items())
    if not axes:
        return [("", [], {})]
    out = []
    for combo in itertools.product(*[a["values"] for _, a in axes]):
        suffix = "".join(f"-{name}{v}" for (name, _), v in zip(axes, combo))
        args = [f"{a['arg']}={v}" for (_, a), v in zip(axes, combo)]
        out.append((suffix, args, {name: v for (name, _), v in zip(axes, combo)}))
    return out


def _evaluate_cmd(py: str, out: Path, cell: str, options: dict, tags: dict) -> list:
    # a cell under a state space's folder (rigid/world) is named as its model is (rigid_world)
    cmd = [py, "-m", "lit_symplan", "evaluate", "--out", str(out), "--cell", cell.replace("/", "_")]
    options = dict(options)
    given = options.pop("tag", None)
    given = [given] if isinstance(given, str) else list(given or [])
    merged = {t.split("=", 1)[0]: t for t in given}           # a varied axis overrides a fixed tag
    merged.update({k: f"{k}={v}" for k, v in tags.items()})
    for k, v in options.items():
        if v is True:                    # a flag such as no-residual: true
            cmd.append(f"--{k}")
        elif v is not False and v is not None:
            cmd += [f"--{k}", str(v)]
    for t in merged.values():
        cmd += ["--tag", t]
    return cmd


def run_identity_args(cell: str, suffix: str, seed: int, scale_path: str | None) -> list[str]:
    """The W&B name and group fit would give the run itself (lightning/wandb_run.py), with the
    varied values in the cell: name <cell><suffix>-<scale>-s<seed>, group <cell><suffix>."""
    scale = Path(scale_path).stem if scale_path else "base"
    cell = cell.replace("/", "_")                         # rigid/world -> rigid_world, its model's name
    return [f"--run.scale={scale}", f"--run.name={cell}{suffix}-{scale}-s{seed}",
            f"--run.group={cell}{suffix}"]


def plan_runs(grid: dict) -> list[Run]:
    from ..data.paths import inside
    runs = []
    py = sys.executable
    threads = str(grid.get("threads_per_run", 1))
    base_eval = grid.get("evaluate") or {}
    for cell, (suffix, vary_args, tags) in itertools.product(grid["cells"], _variants(grid)):
        for seed in grid["seeds"]:
            run_dir = inside(grid["out"], Path(grid["out"]) / f"{cell}{suffix}" / f"seed{seed}",
                             "run directory")
            fit = [py, "-m", "lit_symplan", "fit", "--config", f"configs/cells/{cell}.yaml"]
            if grid.get("scale"):
                fit += ["--config", grid["scale"]]
            fit += [f"--seed_everything={seed}", f"--trainer.default_root_dir={run_dir}"]
            fit += run_identity_args(cell, suffix, seed, grid.get("scale"))
            # "{run_dir}" in a fit argument becomes this run's directory (e.g. a logger save_dir)
            fit += [str(a).replace("{run_dir}", str(run_dir)) for a in grid.get("fit_args", [])]
            fit += list((grid.get("cell_args") or {}).get(cell, []))
            fit += vary_args                                  # last, so the varied value wins
            evals = {"eval": _evaluate_cmd(py, run_dir / "eval", cell, base_eval, tags)}
            for name, over in (grid.get("extra_evaluations") or {}).items():
                inside(run_dir, run_dir / f"eval_{name}", "evaluation directory")
                evals[f"eval_{name}"] = _evaluate_cmd(py, run_dir / f"eval_{name}", cell,
                                                      {**base_eval, **over}, tags)
            env = {"OMP_NUM_THREADS": threads, "NUMBA_NUM_THREADS": threads, "MKL_NUM_THREADS": threads}
            runs.append(Run(f"{cell}{suffix}", seed, run_dir, fit, evals, env,
                            grid.get("checkpoint", "best")))
    return runs


def summary_path(grid: dict) -> Path:
    """<out>/sweep_<name>.json, checked to stay under out (``data.paths``)."""
    from ..data.paths import inside, plain_name
    name = plain_name(grid.get("name", "grid"), "grid name")
    return inside(grid["out"], Path(grid["out"]) / f"sweep_{name}.json", "sweep summary")


def find_checkpoint(run_dir: Path, which: str = "best") -> Path:
    """The checkpoint a fit left under run_dir: the newest best-validation one (falling back to
    the final state), or with which="last" the final state: of every end-of-epoch file
    (last.ckpt, a last-vN.ckpt an older version left) the furthest trained, as ``fit
    --ckpt_path last`` picks it (``lightning.checkpoint.last_checkpoints``)."""
    if which not in CHECKPOINTS:
        raise ValueError(f"checkpoint must be one of {CHECKPOINTS}, got {which!r}")
    ckpts = sorted(run_dir.rglob("*.ckpt"), key=lambda p: p.stat().st_mtime)
    if not ckpts:
        raise FileNotFoundError(f"no checkpoint under {run_dir}")
    from ..lightning.checkpoint import is_last_name, last_checkpoints
    best = [c for c in ckpts if not is_last_name(c.name)]
    if which == "best" and best:
        return best[-1]
    try:
        return last_checkpoints([run_dir])[0]
    except FileNotFoundError:
        raise FileNotFoundError(f"no last.ckpt under {run_dir}") from None


def execute(run: Run) -> dict:
    """Fit then evaluate one run in subprocesses; a failure is reported, never raised, so one
    bad run cannot stop the others."""
    try:
        return _execute(run)
    except Exception as exc:  # noqa: BLE001 - reported per run in the summary
        return {"cell": run.cell, "seed": run.seed, "status": f"failed: {type(exc).__name__}: {exc}"}


def _execute(run: Run) -> dict:
    """Fit then evaluate one run in subprocesses; logs go to run_dir/fit.log and
    run_dir/<evaluation>/evaluate.log."""
    if run.done:
        return {"cell": run.cell, "seed": run.seed, "status": "skipped"}
    run.run_dir.mkdir(parents=True, exist_ok=True)
    from .parent_watch import PARENT_ENV
    env = {**os.environ, **run.env, PARENT_ENV: str(os.getpid())}    # the children die with this sweep
    t0 = time.time()
    if not (run.run_dir / "fit.done").exists() or not any(run.run_dir.rglob("*.ckpt")):
        # a fit stopped part-way (killed, machine lost) resumes from its per-epoch last.ckpt
        resume = any(run.run_dir.rglob("last.ckpt"))
        cmd = run.fit_cmd + (["--ckpt_path", "last"] if resume else [])
        with open(run.run_dir / "fit.log", "a" if resume else "w") as log:
            rc = subprocess.call(cmd, stdout=log, stderr=subprocess.STDOUT, env=env)
        if rc != 0:
            return {"cell": run.cell, "seed": run.seed,
                    "status": f"fit failed (rc={rc}, see {run.run_dir / 'fit.log'})"}
        from ..data.shards import atomic_write_json  # torch (via Scene): not at --help
        atomic_write_json(run.run_dir / "fit.done", {"seconds": time.time() - t0})
    ckpt = find_checkpoint(run.run_dir, run.checkpoint)
    for name, cmd in run.evals.items():
        if run.eval_done(name):
            continue
        # the log sits inside the evaluation's own folder, so a glob such as eval_clutter* names
        # evaluation folders only
        log_path = run.run_dir / name / "evaluate.log"
        log_path.parent.mkdir(parents=True, exist_ok=True)
        with open(log_path, "w") as log:
            rc = subprocess.call(cmd + ["--ckpt", str(ckpt), "--seed", str(run.seed)],
                                 stdout=log, stderr=subprocess.STDOUT, env=env)
        if rc != 0:
            return {"cell": run.cell, "seed": run.seed,
                    "status": f"evaluate failed (rc={rc}, see {log_path})"}
    return {"cell": run.cell, "seed": run.seed, "status": "ok", "seconds": round(time.time() - t0, 1)}


def _earlier_results(summary: Path) -> dict:
    """{(cell, seed): entry} of the finished runs a previous sweep's summary recorded, so a resumed
    sweep's summary still names every run of its grid (those it skipped as done included)."""
    import json
    try:
        entries = json.loads(summary.read_text()).get("results") or []
    except (OSError, ValueError, AttributeError):
        return {}
    return {(e.get("cell"), e.get("seed")): e for e in entries
            if isinstance(e, dict) and e.get("status") in ("ok", "done earlier")}


def _ray_execute(runs: list[Run], address: str | None) -> list[dict]:
    import ray  # optional extra: lit_symplan[ray]
    ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)
    remote = ray.remote(num_cpus=1)(execute)
    return ray.get([remote.remote(r) for r in runs])


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m lit_symplan sweep", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--grid", required=True, action="append",
                    help="grid YAML (see above); repeat to run several grids through one pool")
    ap.add_argument("--seeds", type=int, default=None, help="use seeds 0..N-1 (overrides the grid)")
    ap.add_argument("--parallel", type=int, default=1, help="runs at a time on this machine")
    ap.add_argument("--backend", choices=["local", "ray"], default=None,
                    help="where runs go: a local process pool or Ray tasks (default local)")
    ap.add_argument("--ray-address", default=None,
                    help="ray.init(address=...): 'auto', 'ray://host:10001'; default local Ray")
    ap.add_argument("--dry-run", action="store_true", help="print the commands and exit")
    ap.add_argument("--no-progress", action="store_true", help="no progress bars (they go to stderr)")
    return ap


def main(argv=None, command: str = "sweep") -> int:
    args = build_parser().parse_args(argv)
    if args.parallel < 1:
        raise ValueError(f"--parallel must be >= 1, got {args.parallel}")
    grids = [load_grid(g, args.seeds) for g in args.grid]        # every grid checked before any work
    plans = [plan_runs(g) for g in grids]
    for g in grids:                   # every path a grid derives is checked before any work
        summary_path(g)
    runs = [r for plan in plans for r in plan]
    if len({r.run_dir for r in runs}) != len(runs):
        raise ValueError("two grids plan the same run directory; give them different `out` or cells")
    if args.dry_run:
        for r in runs:
            print(("[done] " if r.done else "") + " ".join(r.fit_cmd))
        return 0
    from contextlib import ExitStack

    from tqdm import tqdm

    from ..data.lock import output_lock
    with ExitStack() as held:       # a second sweep on one output root is refused before any run
        for out in dict.fromkeys(str(g["out"]) for g in grids):
            held.enter_context(output_lock(out, "sweep"))
        return _sweep(args, grids, plans, runs, tqdm)


def _sweep(args, grids, plans, runs, tqdm) -> int:
    todo = [r for r in runs if not r.done]
    names = ", ".join(str(g.get("name", p)) for g, p in zip(grids, args.grid))
    print(f"sweep {names}: {len(runs)} runs, {len(runs) - len(todo)} already done", file=sys.stderr)
    if args.backend == "ray":
        results = _ray_execute(todo, args.ray_address)
    else:
        with ThreadPoolExecutor(args.parallel) as pool:   # each run is its own process
            results = list(tqdm(pool.map(execute, todo), total=len(todo), desc="runs", unit="run",
                                disable=args.no_progress))
    failed = [r for r in results if r["status"] not in ("ok", "skipped")]
    for r in results:
        print(f"  {r['cell']:<28} seed {r['seed']}: {r['status']}")
    by_dir = {r.run_dir: res for r, res in zip(todo, results)}
    for grid, plan in zip(grids, plans):
        summary = summary_path(grid)
        summary.parent.mkdir(parents=True, exist_ok=True)
        earlier = _earlier_results(summary)
        mine = [by_dir[r.run_dir] if r.run_dir in by_dir else
                earlier.get((r.cell, r.seed), {"cell": r.cell, "seed": r.seed, "status": "done earlier"})
                for r in plan]
        from ..data.shards import atomic_write_json
        atomic_write_json(summary, {"grid": grid, "results": mine}, sort_keys=False, default=str)
        print(f"wrote {summary}; collect with: python -m lit_symplan report {grid['out']}/*/seed*/eval",
              file=sys.stderr)
    return 1 if failed else 0

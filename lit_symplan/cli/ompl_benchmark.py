"""`python -m lit_symplan ompl-benchmark --ckpt CKPT [--envs 250-299] [--pairs 1]
[--baselines RRTConnect PRM BITstar] [--runs 1] [--max-time 10] [--compare-hybrid] [--out DIR]`

OMPL's own harness (``ompl.tools.Benchmark``) on held-out problems of the checkpoint's state
space: per problem, the learned planner (``lit_symplan.ompl.LearnedPlanner``, the hybrid's stages
judged by our checks as OMPL validity checker and motion validator) beside OMPL's planners, each
run timed by OMPL. Writes DIR/logs/query_<q>.log (OMPL's log, one experiment per problem, with
the learned planner's settings and per-run stage added: lit_symplan/ompl/harness.py),
DIR/benchmark.db (OMPL's readBenchmarkLog on every log, the database Planner Arena opens) and
DIR/summary.json (per planner: runs, solved, median time; the learned planner's stages; with
--compare-hybrid also ``Hybrid.plan`` on each problem with the same rng, i.e. ``evaluate --planner
hybrid``'s query: its success and whether its path is the learned planner's first run's) and
DIR/first_runs.npz (the learned planner's first-run path of query q as ``q<q>``, when solved).
"""
from __future__ import annotations

import argparse

DEFAULT_OUT = "outputs/ompl_benchmark"


def build_parser() -> argparse.ArgumentParser:
    from .planning_options import add_hybrid_args
    ap = argparse.ArgumentParser(prog="python -m lit_symplan ompl-benchmark", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ckpt", required=True,
                    help="checkpoint of the learned planner (its state space is the run's)")
    ap.add_argument("--envs", default="250-299",
                    help="environments, a range or list such as 250-299 (default: the 50 held-out ones)")
    ap.add_argument("--pairs", type=int, default=10, help="start-goal pairs per environment")
    ap.add_argument("--seed", type=int, default=0,
                    help="random seed: the learned planner's rng for query q is seeded by (seed, q)")
    ap.add_argument("--steps", type=int, default=8,
                    help="integration steps of the learned stage (default 8, as evaluate --planner hybrid)")
    ap.add_argument("--baselines", nargs="+", default=["RRTConnect", "PRM", "BITstar"],
                    help="OMPL geometric planners beside ours, by class name (default RRTConnect PRM "
                         "BITstar)")
    ap.add_argument("--fallback", default="RRTConnect",
                    help="the OMPL planner the learned planner falls back to (default RRTConnect; none: "
                         "no fallback)")
    ap.add_argument("--runs", type=int, default=1, help="runs of each planner per problem (OMPL's runCount)")
    ap.add_argument("--max-time", type=float, default=10.0,
                    help="seconds per run (OMPL's maxTime, default 10)")
    ap.add_argument("--max-mem", type=float, default=4096.0, help="MB per run (OMPL's maxMem, default 4096)")
    ap.add_argument("--simplify", action="store_true",
                    help="let OMPL simplify every solved path and record the simplified one too")
    ap.add_argument("--compare-hybrid", action="store_true",
                    help="also plan each problem with Hybrid.plan (evaluate --planner hybrid's query) and "
                         "compare")
    ap.add_argument("--out", default=DEFAULT_OUT, help=f"output directory (default {DEFAULT_OUT})")
    add_hybrid_args(ap)
    return ap


def main(argv=None, command: str = "ompl-benchmark") -> int:
    args = build_parser().parse_args(argv)
    import json
    import sys
    from pathlib import Path

    import numpy as np

    from ..benchmark.problems import parse_env_range
    from ..data.shards import atomic_write_bytes
    from ..eval.protocol import problem_set
    from ..planner import Planner
    from ..planners.quality import path_length
    from ..report.ompl_log import write_database
    from .planning_options import hybrid_from_args

    if args.runs < 1 or not args.max_time > 0 or not args.max_mem > 0 or args.pairs < 1:
        raise ValueError("--runs and --pairs must be >= 1, --max-time and --max-mem positive")
    from ..ompl.harness import benchmark_problem, check_baselines
    from ..ompl.params import PARSERS
    check_baselines(args.baselines)
    fallback = PARSERS["fallback"](args.fallback)
    sampler = Planner.from_checkpoint(args.ckpt)
    hybrid = hybrid_from_args(sampler, args, None, steps=args.steps)
    space = hybrid.space
    problems, scenes = problem_set(parse_env_range(args.envs), args.pairs, space=space)
    out = Path(args.out)
    (out / "logs").mkdir(parents=True, exist_ok=True)
    p0 = problems[0]
    hybrid.warm_up(scenes[p0.env_index], p0.start, p0.goal, np.random.default_rng(0))  # compile first
    logs, queries, first_runs = [], [], {}
    for q, p in enumerate(problems):
        runs = benchmark_problem(hybrid, space, scenes[p.env_index], p, q, baselines=args.baselines,
                                 runs=args.runs, time_limit=args.max_time, memory_mb=args.max_mem,
                                 seed=args.seed, experiment=f"lit_symplan_{space.name}_heldout",
                                 simplify=args.simplify,
                                 settings={"fallback": fallback})
        log = out / "logs" / f"query_{q}.log"
        atomic_write_bytes(log, lambda f, text=runs.log: f.write(text.encode()))
        logs.append(log)
        if runs.paths[0] is not None:
            first_runs[f"q{q}"] = runs.paths[0]
        record = {"query": q, "environment": p.env_index, "pair": p.pair_index,
                  "stages": [s for s, _ in runs.stages], "solved": [x is not None for x in runs.paths]}
        if args.compare_hybrid:
            res = hybrid.plan(scenes[p.env_index], p.start, p.goal, np.random.default_rng([args.seed, q]))
            first = runs.paths[0]
            record["hybrid"] = {"solved": bool(res.success), "stage": res.info.get("stage"),
                                "same_path": bool(first is not None and res.path is not None
                                                  and first.shape == res.path.shape
                                                  and np.array_equal(first, res.path)),
                                "length": float(path_length(space.path_coordinates(res.path)))
                                if res.path is not None else None}
        queries.append(record)
        print(f"query {q}: {record['stages']}", file=sys.stderr)
    db = write_database(logs, out / "benchmark.db")
    summary = {"checkpoint": str(args.ckpt), "state_space": space.name, "envs": args.envs,
               "pairs": args.pairs, "seed": args.seed, "runs": args.runs, "max_time": args.max_time,
               "planners": planner_table(db), "queries": queries}
    if args.compare_hybrid:
        summary["vs_hybrid"] = {
            "problems": len(queries),
            "ompl_first_run_solved": sum(r["solved"][0] for r in queries),
            "hybrid_solved": sum(r["hybrid"]["solved"] for r in queries),
            "same_path": sum(r["hybrid"]["same_path"] for r in queries),
            "same_stage": sum(r["hybrid"]["stage"] == r["stages"][0] for r in queries)}
    atomic_write_bytes(out / "first_runs.npz", lambda f: np.savez(f, **first_runs))
    atomic_write_bytes(out / "summary.json", lambda f: f.write(json.dumps(summary, indent=1).encode()))
    print(f"wrote {db} (OMPL's reader on {len(logs)} logs; open it in Planner Arena) and "
          f"{out / 'summary.json'}", file=sys.stderr)
    return 0


def planner_table(db) -> dict:
    """{planner: runs, solved, median time} read back from OMPL's database."""
    import sqlite3
    con = sqlite3.connect(str(db))
    try:
        rows = con.execute("SELECT p.name, r.solved, r.time FROM runs r JOIN plannerConfigs p "
                           "ON r.plannerid = p.id").fetchall()
    finally:
        con.close()
    out = {}
    for name, solved, t in rows:
        e = out.setdefault(name, {"runs": 0, "solved": 0, "times": []})
        e["runs"] += 1
        e["solved"] += int(solved or 0)
        e["times"].append(float(t))
    import statistics
    return {n: {"runs": e["runs"], "solved": e["solved"], "median_time": statistics.median(e["times"])}
            for n, e in sorted(out.items())}

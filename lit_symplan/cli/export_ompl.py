"""`python -m lit_symplan export-ompl RESULTS_DIR... --out bench.log [--db bench.db]`

Writes OMPL's benchmark log for the given `evaluate --out` directories (learned and classical,
all on the same problems): one experiment, one planner entry per directory, one run per query
with time, solved, solution length, clearance and smoothness (lit_symplan/report/ompl_log.py).
``--db`` also runs OMPL's own reader (ompl.tools.readBenchmarkLog) on it and writes the SQLite
database Planner Arena opens (the same as `ompl_benchmark_statistics bench.log -d bench.db`).
"""
from __future__ import annotations

import argparse


def build_parser() -> argparse.ArgumentParser:
    from ..report.ompl_log import DEFAULT_EXPERIMENT, PICKS
    ap = argparse.ArgumentParser(prog="python -m lit_symplan export-ompl", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="result directories written by `evaluate --out`")
    ap.add_argument("--out", required=True, help="the benchmark log file to write (e.g. bench.log)")
    ap.add_argument("--db", default=None, help="also write OMPL's SQLite database here (e.g. bench.db)")
    ap.add_argument("--experiment", default=DEFAULT_EXPERIMENT, help="the experiment's name (one word)")
    ap.add_argument("--pick", choices=PICKS, default="shortest",
                    help="which free sample a learned planner returns (default: the shortest)")
    ap.add_argument("--time-limit", type=float, default=0.0,
                    help="seconds per run written in the log's header (default 0: the planners' budgets are "
                         "counts, not times)")
    return ap


def main(argv=None, command: str = "export-ompl") -> int:
    args = build_parser().parse_args(argv)
    import sys
    from pathlib import Path

    from ..data.shards import atomic_write_bytes
    from ..report.ompl_log import (
        benchmark_log,
        check_experiment_name,
        data_date,
        load_entries,
        write_database,
    )
    check_experiment_name(args.experiment)
    if args.time_limit < 0:
        raise ValueError(f"--time-limit must be >= 0 seconds, got {args.time_limit}")
    entries = load_entries(args.runs)
    text = benchmark_log(entries, experiment=args.experiment, pick=args.pick, time_limit=args.time_limit,
                         date=data_date(args.runs))
    out = Path(args.out)
    atomic_write_bytes(out, lambda f: f.write(text.encode()))
    print(f"wrote {out}: {len(entries)} planners x {len(entries[0][0]['free'])} runs", file=sys.stderr)
    if args.db:
        print(f"wrote {write_database(out, args.db)} with OMPL's reader (open it in Planner Arena)",
              file=sys.stderr)
    return 0

"""`python -m lit_symplan compare`: paired bootstrap over environments, and across-seed summaries.

    compare A.npz B.npz                      paired bootstrap of free(A) - free(B) on the same problems
    compare A1 A2 A3 --vs B1 B2 B3           across-seed mean +/- SE of each group, the seed-matched
                                             difference (pairs in the order given) and the paired
                                             bootstrap of every seed pair
    compare --seeds R1 R2 R3                 across-seed mean +/- SE of one configuration
Options: --metric free|best_of_k, --boot 10000, --seed 0, --json OUT.json. Results paths may be
directories holding results.npz.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m lit_symplan compare",
                                 description="Paired bootstrap over environments between results files.")
    ap.add_argument("results", nargs="+", help="results.npz files (or directories holding one)")
    ap.add_argument("--vs", nargs="+", default=None, help="second group of runs (seed-matched by order)")
    ap.add_argument("--seeds", action="store_true",
                    help="treat all positional results as seeds of one config")
    ap.add_argument("--metric", default="free", choices=("free", "best_of_k"))
    ap.add_argument("--unit", default="environment", choices=("environment", "query"),
                    help="what the paired bootstrap resamples: environments (the paper's), or queries "
                         "(one-environment runs, where there is one environment only)")
    ap.add_argument("--boot", type=int, default=10_000, help="bootstrap replicates")
    ap.add_argument("--seed", type=int, default=0, help="bootstrap seed")
    ap.add_argument("--json", default=None, help="also write the numbers to this JSON file")
    return ap


def _rate(d, metric):
    from ..eval.metrics import best_of_k, free_rate
    return free_rate(d["free"]) if metric == "free" else best_of_k(d["free"])


def _fmt_pair(r: dict, a: str, b: str) -> str:
    lo, hi = r["ci95"]
    return (f"{a} - {b} ({r['metric']}): {r['rate_a']:.2f} - {r['rate_b']:.2f} = {r['diff']:+.2f} points, "
            f"95% CI [{lo:+.2f}, {hi:+.2f}], SE {r['se']:.2f} paired vs {r['se_unpaired']:.2f} unpaired "
            f"({r['environments']} {'queries' if r.get('unit') == 'query' else 'environments'}, "
            f"B={r['n_boot']})")


def _paper_line(a, b, metric: str):
    """The paper's figure for the same comparison, or None: only where both runs are on the
    held-out protocol, the metric is the free rate and the paper reports both (different) cells."""
    from ..eval.paper import CLASSICAL, TRAIN_ENVS, paper_difference
    from ..eval.results import on_heldout_protocol
    point_mass = all(str(np.asarray(d.get("state_space", "r3"))) == "r3" for d in (a, b))
    if metric != "free" or not point_mass or not (on_heldout_protocol(a) and on_heldout_protocol(b)):
        return None                      # the paper's paired figures are the point mass's
    ca, cb = (str(np.asarray(d.get("planner_name", ""))) for d in (a, b))
    p = paper_difference(ca, cb) if ca != cb else None   # one cell twice: a knob, not the paper's
    if p is None:
        return None
    ci = f", 95% CI [{p['ci95'][0]:+.2f}, {p['ci95'][1]:+.2f}]" if "ci95" in p else ""
    # The files do not say how their models were trained, so the line says how the paper's were.
    learned = [c for c in (ca, cb) if c not in CLASSICAL]
    trained = (f"; its {' and '.join(learned)} trained to convergence on {TRAIN_ENVS} environments"
               if learned else "")
    return (f"(paper, {ca} - {cb} on its 500 held-out problems: {p['diff']:+.2f} points{ci}; "
            f"free {p['rate_a']:.2f} and {p['rate_b']:.2f}{trained})")


def main(argv=None, command: str = "compare") -> int:
    args = build_parser().parse_args(argv)
    from ..eval.bootstrap import across_seeds, paired_bootstrap, seed_matched
    from ..eval.results import load_benchmark_results as load_results

    if args.boot < 2:
        raise ValueError(f"--boot must be >= 2, got {args.boot}")
    out: dict = {}
    A = [load_results(p) for p in args.results]
    if args.seeds or (args.vs is None and len(A) != 2):
        s = across_seeds([_rate(d, args.metric) for d in A])
        print(f"{len(A)} runs ({args.metric}): {s['mean']:.2f} +/- {s['se']:.2f} (SE across seeds; "
              f"values {', '.join(f'{v:.2f}' for v in s['values'])})")
        out["group"] = s
    elif args.vs is None:
        r = paired_bootstrap(A[0], A[1], metric=args.metric, n_boot=args.boot, seed=args.seed,
                             unit=args.unit)
        print(_fmt_pair(r, args.results[0], args.results[1]))
        out["paired"] = r
        line = _paper_line(A[0], A[1], args.metric)
        if line:
            print(line)
    else:
        B = [load_results(p) for p in args.vs]
        ra, rb = [_rate(d, args.metric) for d in A], [_rate(d, args.metric) for d in B]
        ga, gb = across_seeds(ra), across_seeds(rb)
        print(f"A: {ga['mean']:.2f} +/- {ga['se']:.2f} over {ga['n']} runs;  "
              f"B: {gb['mean']:.2f} +/- {gb['se']:.2f} over {gb['n']} runs ({args.metric}, SE across seeds)")
        out.update(a=ga, b=gb)
        if len(A) == len(B):
            m = seed_matched(ra, rb)
            print(f"seed-matched A - B: {m['mean']:+.2f} +/- {m['se']:.2f} (SE of per-seed differences)")
            out["seed_matched"] = m
            out["pairs"] = []
            for pa, pb, da, db in zip(args.results, args.vs, A, B):
                r = paired_bootstrap(da, db, metric=args.metric, n_boot=args.boot, seed=args.seed,
                                     unit=args.unit)
                print("  " + _fmt_pair(r, pa, pb))
                out["pairs"].append(r)
        else:
            print("groups differ in size: no seed-matched difference", file=sys.stderr)
    if args.json:
        from ..data.shards import atomic_write_json
        atomic_write_json(args.json, out)
    return 0

"""`python -m lit_symplan compare`: paired bootstrap over environments, and across-seed summaries.

    compare A.npz B.npz                      paired bootstrap of free(A) - free(B) on the same problems
    compare A B C ...                        seeds of one configuration (their provenance equal but
                                             the seeds): across-seed mean +/- SE; several
                                             configurations: the paired bootstrap of every pair
    compare A1 A2 A3 --vs B1 B2 B3           across-seed mean +/- SE of each group, the seed-matched
                                             difference (pairs in the order given) and the paired
                                             bootstrap of every seed pair (each group must be seeds
                                             of one configuration)
    compare --seeds R1 R2 R3                 across-seed mean +/- SE; refused unless they are seeds
                                             of one configuration
Every file must carry provenance (``eval.provenance``), which is verified against the file and
its checkpoint; the paper's figure is printed only for two runs on its full protocol.
Options: --metric free|best_of_k, --boot 10000, --seed 0, --out OUT.json (also write the numbers
there; the table always goes to stdout). Results paths may be directories holding results.npz.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

# Below this many resampled units (environments, or queries with --unit query) a paired bootstrap
# interval rests on too few units to mean much; compare says so beside it (the protocol has 50).
FEW_UNITS = 10


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m lit_symplan compare",
                                 description="Paired bootstrap over environments between results files.")
    ap.add_argument("results", nargs="+", help="results.npz files (or directories holding one)")
    ap.add_argument("--vs", nargs="+", default=None, help="second group of runs (seed-matched by order)")
    ap.add_argument("--seeds", action="store_true",
                    help="the positional results are seeds of one configuration (checked from their "
                         "provenance: everything equal but the seeds)")
    ap.add_argument("--metric", default="free", choices=("free", "best_of_k"),
                    help="what is compared: the free rate over all samples, or best-of-K (a query counts "
                         "when any of its samples is free)")
    ap.add_argument("--unit", default="environment", choices=("environment", "query"),
                    help="what the paired bootstrap resamples: environments (the paper's), or queries "
                         "(one-environment runs, where there is one environment only)")
    ap.add_argument("--boot", type=int, default=10_000, help="bootstrap replicates")
    ap.add_argument("--seed", type=int, default=0, help="random seed of the bootstrap resampling")
    ap.add_argument("--out", default=None, metavar="OUT.json",
                    help="also write the numbers to this JSON file")
    ap.add_argument("--json", dest="out", default=None, help=argparse.SUPPRESS)   # --out's older spelling
    return ap


def _rate(d, metric):
    from ..eval.metrics import best_of_k, free_rate
    return free_rate(d["free"]) if metric == "free" else best_of_k(d["free"])


def _fmt_pair(r: dict, a: str, b: str) -> str:
    lo, hi = r["ci95"]
    few = (f"; only {r['environments']} {'queries' if r.get('unit') == 'query' else 'environments'}, "
           f"fewer than {FEW_UNITS}: the interval is rough" if r["environments"] < FEW_UNITS else "")
    return (f"{a} - {b} ({r['metric']}): {r['rate_a']:.2f} - {r['rate_b']:.2f} = {r['diff']:+.2f} points, "
            f"95% CI [{lo:+.2f}, {hi:+.2f}], SE {r['se']:.2f} paired vs {r['se_unpaired']:.2f} unpaired "
            f"({r['environments']} {'queries' if r.get('unit') == 'query' else 'environments'}, "
            f"B={r['n_boot']}{few})")


def _paper_line(a, b, metric: str):
    """The paper's figure for the same comparison, or None: only where both runs are on the
    held-out protocol, the metric is the free rate and the paper reports both (different) cells."""
    from ..report.paper import CLASSICAL, TRAIN_ENVS, paper_difference
    point_mass = all(str(np.asarray(d.get("state_space", "r3"))) == "r3" for d in (a, b))
    if metric != "free" or not point_mass or not (a["provenance"]["protocol"]["full"]
                                                  and b["provenance"]["protocol"]["full"]):
        return None                      # the paper's paired figures are the point mass's full protocol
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


def _load(path):
    """A results file that passes ``evaluate --recheck``'s checks (``require_consistent``: the
    benchmark's scenes and queries, a whole query set, every flag and clearance re-derived) with
    its provenance verified (refused without one). metrics.json is never read."""
    from ..eval.provenance import verify
    from ..eval.results import load_benchmark_results, require_consistent
    d = load_benchmark_results(path)
    require_consistent(d, str(path))
    verify(d, name=str(path))
    return d


def _one_configuration(runs, paths) -> str | None:
    """None if the runs are seeds of one configuration, else the first difference, in words."""
    from ..eval.provenance import config_key, first_difference
    keys = [config_key(d["provenance"]) for d in runs]
    for k, p in zip(keys[1:], paths[1:]):
        diff = first_difference(keys[0], k)
        if diff:
            return f"{paths[0]} and {p} differ in {diff}"
    return None


def _distinct_seeds(runs, paths) -> str | None:
    """None if the runs are distinct seeds: trained models from different checkpoints and training
    seeds, a classical planner's runs with different sampling seeds; else the first repeat."""
    seen: dict = {}
    for d, p in zip(runs, paths):
        prov = d["provenance"]
        tr = prov.get("training") or {}
        if tr:
            keys = [("checkpoint", tr.get("ckpt_sha256")), ("training seed", tr.get("seed"))]
        else:
            keys = [("sampling seed", (prov.get("protocol") or {}).get("seed"))]
        for what, v in keys:
            if v is None:
                return f"{p} does not record its {what}, so it cannot count as a seed"
            if (what, v) in seen:
                return f"{seen[(what, v)]} and {p} have the same {what} ({v}): one run, not two seeds"
            seen[(what, v)] = p
    return None


def _seeds_problem(runs, paths) -> str | None:
    return _one_configuration(runs, paths) or _distinct_seeds(runs, paths)


def main(argv=None, command: str = "compare") -> int:
    args = build_parser().parse_args(argv)
    from ..eval.bootstrap import across_seeds, paired_bootstrap, seed_matched

    if args.boot < 2:
        raise ValueError(f"--boot must be >= 2, got {args.boot}")
    out: dict = {}
    lines: list[str] = []            # printed once every input and every comparison has passed
    A = [_load(p) for p in args.results]
    if args.vs is None and len(A) < 2:
        raise ValueError("compare needs at least two results files (or --vs with a second group)")
    if args.seeds or (args.vs is None and len(A) > 2 and _one_configuration(A, args.results) is None):
        problem = _seeds_problem(A, args.results)
        if problem:
            raise ValueError(f"--seeds: {problem}")
        s = across_seeds([_rate(d, args.metric) for d in A])
        lines.append(f"{len(A)} seeds of one configuration ({args.metric}): "
                     f"{s['mean']:.2f} +/- {s['se']:.2f} "
              f"(SE across seeds; values {', '.join(f'{v:.2f}' for v in s['values'])})")
        out["group"] = s
    elif args.vs is None and len(A) > 2:
        lines.append(f"{len(A)} runs of different configurations ({_one_configuration(A, args.results)}): "
              f"the paired bootstrap of every pair")
        out["pairwise"] = []
        for i in range(len(A)):
            for j in range(i + 1, len(A)):
                r = paired_bootstrap(A[i], A[j], metric=args.metric, n_boot=args.boot, seed=args.seed,
                                     unit=args.unit)
                lines.append("  " + _fmt_pair(r, args.results[i], args.results[j]))
                out["pairwise"].append({"a": args.results[i], "b": args.results[j], **r})
    elif args.vs is None:
        r = paired_bootstrap(A[0], A[1], metric=args.metric, n_boot=args.boot, seed=args.seed,
                             unit=args.unit)
        lines.append(_fmt_pair(r, args.results[0], args.results[1]))
        out["paired"] = r
        line = _paper_line(A[0], A[1], args.metric)
        if line:
            lines.append(line)
    else:
        B = [_load(p) for p in args.vs]
        for group, paths in ((A, args.results), (B, args.vs)):
            problem = _seeds_problem(group, paths)
            if problem:
                raise ValueError(f"--vs groups must each be seeds of one configuration: {problem}")
        ra, rb = [_rate(d, args.metric) for d in A], [_rate(d, args.metric) for d in B]
        ga, gb = across_seeds(ra), across_seeds(rb)
        lines.append(f"A: {ga['mean']:.2f} +/- {ga['se']:.2f} over {ga['n']} runs;  "
              f"B: {gb['mean']:.2f} +/- {gb['se']:.2f} over {gb['n']} runs ({args.metric}, SE across seeds)")
        out.update(a=ga, b=gb)
        if len(A) == len(B):
            m = seed_matched(ra, rb)
            lines.append(f"seed-matched A - B: {m['mean']:+.2f} +/- {m['se']:.2f} "
                         f"(SE of per-seed differences)")
            out["seed_matched"] = m
            out["pairs"] = []
            for pa, pb, da, db in zip(args.results, args.vs, A, B):
                r = paired_bootstrap(da, db, metric=args.metric, n_boot=args.boot, seed=args.seed,
                                     unit=args.unit)
                lines.append("  " + _fmt_pair(r, pa, pb))
                out["pairs"].append(r)
        else:
            print("groups differ in size: no seed-matched difference", file=sys.stderr)
    print("\n".join(lines))
    if args.out:
        from ..data.shards import atomic_write_json
        atomic_write_json(args.out, out)
        print(f"wrote {args.out}", file=sys.stderr)
    return 0

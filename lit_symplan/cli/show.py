"""`python -m lit_symplan show --results DIR/results.npz --query Q`: interactive 3D view (plotly HTML).

Free samples green, colliding ones red with the colliding segments marked; writes
``<results dir>/query_<Q>.html`` (or --out) with plotly.js embedded, so it opens offline.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m lit_symplan show", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--results", required=True, help="results.npz (or the directory holding it)")
    ap.add_argument("--query", type=int, required=True, help="query index into the results (0..Q-1)")
    ap.add_argument("--out", default=None,
                    help="HTML file to write (default: query_<Q>.html beside the results file)")
    ap.add_argument("--max-samples", type=int, default=20, help="samples drawn per query")
    ap.add_argument("--cdn", action="store_true", help="load plotly.js from the CDN (smaller file)")
    return ap


def main(argv=None, command: str = "show") -> int:
    args = build_parser().parse_args(argv)
    from ..eval.results import load_results
    from ..eval.show import query_figure, save_html
    d = load_results(args.results)
    fig = query_figure(d, args.query, max_paths=args.max_samples)
    res = Path(args.results)
    out = Path(args.out) if args.out else (res if res.is_dir() else res.parent) / f"query_{args.query}.html"
    save_html(fig, out, offline=not args.cdn)
    free = d["free"][args.query]
    print(f"query {args.query}: {int(free.sum())}/{free.size} samples free")
    print(f"wrote {out}", file=sys.stderr)
    return 0

"""`python -m lit_symplan show --results DIR/results.npz --query Q`: interactive 3D view (plotly HTML).

Free samples green, colliding ones red with the colliding segments marked; writes
``<results dir>/query_<Q>.html`` (or --out) with plotly.js embedded, so it opens offline.
"""
from __future__ import annotations

import argparse
from pathlib import Path


def main(argv=None, command: str = "show") -> int:
    ap = argparse.ArgumentParser(prog="python -m lit_symplan show", description=__doc__)
    ap.add_argument("--results", required=True, help="results.npz (or the directory holding it)")
    ap.add_argument("--query", type=int, required=True, help="query index into the results (0..Q-1)")
    ap.add_argument("--out", default=None, help="HTML file to write")
    ap.add_argument("--max-samples", type=int, default=20, help="samples drawn per query")
    ap.add_argument("--cdn", action="store_true", help="load plotly.js from the CDN (smaller file)")
    args = ap.parse_args(argv)
    from ..eval.results import load_results
    from ..eval.show import query_figure, save_html
    d = load_results(args.results)
    fig = query_figure(d, args.query, max_paths=args.max_samples)
    res = Path(args.results)
    out = Path(args.out) if args.out else (res if res.is_dir() else res.parent) / f"query_{args.query}.html"
    save_html(fig, out, offline=not args.cdn)
    free = d["free"][args.query]
    print(f"query {args.query}: {int(free.sum())}/{free.size} samples free -> {out}")
    return 0

"""`python -m lit_symplan report <result dirs...> [--out DIR]`: tables in the paper's layout + figures.

Writes DIR/report.md (DIR: --out, default outputs/report; Table floors, two-by-two, replications,
other cells, the paper's orderings and the questions beyond it with paired-bootstrap intervals;
ours beside the paper's, "not run" where no run was given; docs/report.md) and DIR/fig1_teaser.png,
fig2a_scaling.png, fig2b_epochs.png, and the compute-matched figures fig3a_success_vs_samples.png,
fig3b_free_vs_nfe.png, fig3c_success_vs_seconds.png (eval/curves.py). Each result dir is an
`evaluate --out` directory; its cell is metrics.json's "cell" (set with `evaluate --cell`), and
runs of one cell are treated as seeds.
"""
from __future__ import annotations

import argparse
import sys

from .main import OUTPUT_ROOT

DEFAULT_OUT = f"{OUTPUT_ROOT}/report"


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m lit_symplan report", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="result directories written by `evaluate --out`")
    ap.add_argument("--out", default=DEFAULT_OUT, help=f"output directory (default {DEFAULT_OUT})")
    return ap


def main(argv=None, command: str = "report") -> int:
    args = build_parser().parse_args(argv)
    from ..data.lock import output_lock
    from ..eval.runs import load_run
    from ..report.report import write_report
    runs = [load_run(p) for p in args.runs]
    with output_lock(args.out, "report --out"):       # one report writes a directory at a time
        path = write_report(runs, args.out)
    print(f"wrote {path} and 6 figures for {len(runs)} runs", file=sys.stderr)
    return 0

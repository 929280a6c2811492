"""The rigid-body rows of the paper's Table replications, ours beside the paper's.

    python -m lit_symplan.eval.rigid_table --floor DIR --world DIR --reduced DIR [--label "20 ep."]

Each DIR holds a ``metrics.json`` written by ``python -m lit_symplan evaluate --domain rigid ...
--out DIR`` (or ``evaluate --ckpt RIGID_CKPT --out DIR``).
Prints a markdown table: free rate (%) of world and reduced, the gap, the ratio, the floor,
with the paper's 20-epoch values (world 2.8, reduced 6.2, gap +3.4, floor 4.8).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .rigid import PAPER


def _free(d: str) -> dict:
    p = Path(d) / "metrics.json"
    if not p.is_file():
        raise FileNotFoundError(f"{p} does not exist "
                                f"(run python -m lit_symplan evaluate --domain rigid --out {d})")
    return json.loads(p.read_text())


def rows(floor: dict, world: dict, reduced: dict, label: str) -> str:
    w, r, f = world["free"], reduced["free"], floor["free"]
    ratio = r / w if w > 0 else float("inf")
    pw, pr = PAPER["world_20ep"], PAPER["reduced_20ep"]
    return "\n".join([
        "| Rigid body (SE(3)) | World | Reduced | Gap | Reduced/World | Floor (geodesic) "
        "| best-of-20 W / R |",
        "|---|---|---|---|---|---|---|",
        f"| ours, {label} | {w:.2f} | {r:.2f} | {r - w:+.2f} | {ratio:.2f}x | {f:.1f} | "
        f"{world['best_of_k']:.1f} / {reduced['best_of_k']:.1f} |",
        f"| paper, 20 ep. | {pw} | {pr} | {pr - pw:+.1f} | {pr / pw:.2f}x | {PAPER['floor']} | - |",
    ])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lit_symplan.eval.rigid_table",
                                 description=__doc__.split("\n")[0])
    ap.add_argument("--floor", required=True)
    ap.add_argument("--world", required=True)
    ap.add_argument("--reduced", required=True)
    ap.add_argument("--label", default="20 ep., CPU scale")
    a = ap.parse_args(argv)
    try:
        print(rows(_free(a.floor), _free(a.world), _free(a.reduced), a.label))
    except (FileNotFoundError, ValueError, KeyError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

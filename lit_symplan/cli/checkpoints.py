"""`python -m lit_symplan checkpoints`: the checkpoints shipped inside the package, with their level.

One row per checkpoint: its name (give it to ``evaluate --ckpt NAME`` or
``lit_symplan.shipped_checkpoint(NAME)``), its role (planner: use it; baseline: the world frame
beside its reduced pair; record: kept to reproduce old rows), its cell, what it is, the free rate
and best-of-20 measured on the 500 held-out problems of its protocol (the point mass's unless the
entry names another, e.g. the arm's), and whether it is above that protocol's floor (the straight
line on the same problems). The levels are data (``lit_symplan/checkpoints/index.yaml``), measured as
RESULTS.md records them; docs/checkpoints.md is this command's table.
"""
from __future__ import annotations

import argparse


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m lit_symplan checkpoints", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--learns", action="store_true", help="only the checkpoints above the floor")
    return ap


def table(index: dict, learns_only: bool = False) -> str:
    """The index as a markdown table, planners above the floor first, then by free rate."""
    floor = index["floor"]
    rows = sorted(index["checkpoints"].items(), key=lambda kv: (not kv[1]["learns"], -float(kv[1]["free"])))
    lines = ["| name | role | cell | free % | best-of-20 % | floor | what it is | measured in |",
             "|---|---|---|---|---|---|---|---|"]
    for name, e in rows:
        if learns_only and not e["learns"]:
            continue
        verdict = ("above" if e["learns"] else "**below**") + (
            "" if e.get("protocol", "pointmass") == "pointmass" else f" ({e['protocol']}'s)")
        lines.append(f"| `{name}` | {e['role']} | {e['cell']} | {float(e['free']):.2f} | "
                     f"{float(e['best_of_20']):.2f} | {verdict} | {e['what']} | {e['source']} |")
    notes = [f"Floor: the {floor['planner']} on the same problems, {float(floor['free']):.2f}% free "
             f"({floor['source']})."]
    for name, p in index.get("protocols", {}).items():      # another state space's problems and floor
        f, members = p["floor"], [n for n, e in index["checkpoints"].items() if e.get("protocol") == name]
        notes.append(f"Protocol `{name}` ({', '.join(members)}): {p['what']}; its floor the {f['planner']}, "
                     f"{float(f['free']):.2f}% free ({f['source']}).")
    return "\n".join(lines) + "\n\n" + "\n\n".join(notes)


def main(argv=None, command: str = "checkpoints") -> int:
    args = build_parser().parse_args(argv)
    from ..presets import checkpoint_index
    print(table(checkpoint_index(), args.learns))
    return 0

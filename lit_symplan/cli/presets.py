"""`python -m lit_symplan presets`: the YAML presets shipped inside the package, one per line.

Any command that takes a config (``fit --config``, ``generate --config``, ``sweep --grid``) accepts
these names from any directory; a file of the same path in the working directory wins.
"""
from __future__ import annotations

import argparse


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m lit_symplan presets", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("prefix", nargs="?", default="",
                    help="only presets whose name starts with this (e.g. configs/cells)")
    return ap


def main(argv=None, command: str = "presets") -> int:
    args = build_parser().parse_args(argv)
    from ..presets import CONFIG_DIR, presets
    names = [n for n in presets() if n.startswith(args.prefix)]
    if not names:
        raise ValueError(f"no packaged preset starts with {args.prefix!r} (presets live under {CONFIG_DIR})")
    print("\n".join(names))
    return 0

"""`python -m lit_symplan generate`: expert shards for a data preset, resumable; or --verify a dataset.

    generate --config configs/data/<preset>.yaml [--out DIR] [--workers N] [--backend ray]
             [--ray-address ADDR] [--no-progress]
    generate --verify DIR

A preset that says ``space: se3`` (configs/data/rigid_*.yaml) generates rigid-body pose shards,
through the same pipeline (workers, Ray, resume, manifest) as the point-mass presets.
Rerunning the same command resumes where a killed run stopped. One run per output directory:
a second is refused in one line naming the first (``data/lock.py``). Exit status: 0 when the
dataset is complete (or verifies), 1 when verification finds a bad path or file, 2 on bad input
or a locked directory.
"""
from __future__ import annotations

import argparse
import sys


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m lit_symplan generate", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    what = ap.add_mutually_exclusive_group(required=True)
    what.add_argument("--config", help="data preset YAML (configs/data/tiny.yaml, quickstart, cpu, paper)")
    what.add_argument("--verify", metavar="DIR", help="recheck every stored path of DIR with the dense check")
    ap.add_argument("--out", help="output directory (default: the config's 'out')")
    ap.add_argument("--workers", type=int, help="local worker processes (default: config, else all cores)")
    ap.add_argument("--backend", choices=["local", "ray"], default=None,
                    help="where tasks run: local worker processes or Ray tasks (default: config, else local)")
    ap.add_argument("--ray-address",
                    help="ray.init(address=...): 'auto', 'ray://host:10001'; default local Ray")
    ap.add_argument("--no-progress", action="store_true", help="no progress bars (they go to stderr)")
    return ap


def main(argv=None, command: str = "generate") -> int:
    args = build_parser().parse_args(argv)
    if args.verify:
        from ..data.verify import verify_dataset

        rep = verify_dataset(args.verify, progress=not args.no_progress)
        print(rep.table())
        return 0 if rep.ok else 1
    from ..data.config import load_config
    from ..data.generate import generate

    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    from ..presets import find_config
    cfg = load_config(find_config(args.config))
    try:
        summary = generate(cfg, out=args.out, workers=args.workers, backend=args.backend,
                           ray_address=args.ray_address, progress=not args.no_progress)
    except KeyboardInterrupt:
        print("interrupted: finished chunks are kept; rerun the same command to resume", file=sys.stderr)
        return 130
    print(summary.table())
    return 0 if summary.manifest["complete"] else 1

"""`python -m lit_symplan couplings --ckpt TEACHER --out DIR`: a teacher's couplings for reflow.

For each environment of ``--envs`` (training environments, default 0-59), ``--pairs`` of its
training start-goal pairs x ``--draws`` prior draws, integrated with ``--steps`` Euler steps of the
teacher; writes DIR/env_XXXX.npz and DIR/couplings.json (``data.couplings``). Resumable: run the
same command again. Then train the student with ``fit`` and ``configs/distill/reflow_cpu.yaml``.
"""
from __future__ import annotations

import argparse
import sys


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m lit_symplan couplings",
                                 description="A trained planner's couplings (x0, Phi(x0)) for reflow.")
    ap.add_argument("--ckpt", required=True, help="the teacher checkpoint")
    ap.add_argument("--out", required=True, help="output directory (shards + couplings.json)")
    ap.add_argument("--envs", default="0-59",
                    help="environments, a range or list such as 0-59 (training ones only, each < 240)")
    ap.add_argument("--pairs", type=int, default=200, help="training start-goal pairs per environment")
    ap.add_argument("--draws", type=int, default=2, help="prior draws per pair")
    ap.add_argument("--steps", type=int, default=8, help="the teacher's Euler steps per draw")
    ap.add_argument("--seed", type=int, default=0, help="random seed of the prior draws")
    ap.add_argument("--no-progress", action="store_true", help="no progress bars (they go to stderr)")
    return ap


def main(argv=None, command: str = "couplings") -> int:
    args = build_parser().parse_args(argv)
    from ..benchmark import parse_env_range
    from ..constants import HELDOUT_START
    envs = parse_env_range(args.envs)
    bad = [e for e in envs if e >= HELDOUT_START - 10]    # 240..249 validate every preset, 250.. are held out
    if bad:
        raise ValueError(f"--envs {args.envs}: environment {bad[0]} is a validation or held-out environment "
                         f"(couplings are built on training environments, < {HELDOUT_START - 10})")
    if not 1 <= args.steps <= 1024:
        raise ValueError(f"--steps must be in 1..1024, got {args.steps}")
    import torch

    from .. import Planner
    from ..lightning.distill import build_couplings
    torch.set_num_threads(max(1, torch.get_num_threads()))
    planner = Planner.from_checkpoint(args.ckpt, precision="32")
    planner.eval()
    from ..data.lock import output_lock
    with output_lock(args.out, "couplings --out"):    # a second run on one directory is refused
        man = build_couplings(planner, args.out, envs, pairs=args.pairs, draws=args.draws, steps=args.steps,
                              seed=args.seed, teacher=args.ckpt, progress=not args.no_progress)
    free = sum(man["free"].values()) / max(1, len(man["free"]))
    print(f"{len(man['sha256'])} environments x {args.pairs} pairs x {args.draws} draws, teacher free "
          f"{free:.2f}% at {args.steps} steps")
    print(f"wrote {args.out}/couplings.json", file=sys.stderr)
    return 0

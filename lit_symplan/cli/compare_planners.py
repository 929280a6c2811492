"""`python -m lit_symplan compare-planners`: the hybrid and the classical planners on the same
problems in one process, queries interleaved (eval/planner_comparison.py).

    compare-planners --ckpt C [--planners hybrid [hybrid+guided] rrt_connect expert chomp trajopt]
                     [--domain pointmass|rigid]
                     [--envs 250-299] [--pairs 10] [--seed 0] [--steps 8] [--precision auto|32|bf16]
                     [--guidance-weight W ...] [--hybrid-samples N ...] [--out DIR]

Writes DIR/<planner>/{results.npz, queries.json, metrics.json} (each readable by compare,
report and ``evaluate --recheck``) and DIR/table.md (DIR: --out, default outputs/compare_planners),
and prints the table. ``hybrid`` samples
without guidance, ``hybrid+guided`` (the same checkpoint) with the ``--guidance-*`` settings, so
both can sit in one interleaved run; only they read ``--ckpt``. The problems and planners are
those of the checkpoint's state space (``--domain`` without one; the rigid body's planners are
hybrid, expert and geodesic, ``planners.planners_for``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .main import OUTPUT_ROOT
from .planning_options import (
    DOMAINS,
    add_guidance_args,
    add_hybrid_args,
    guidance_from_args,
    hybrid_from_args,
    space_from_args,
)

DEFAULT_PLANNERS = {"r3": ("hybrid", "rrt_connect", "expert", "chomp", "trajopt"),
                    "se3": ("hybrid", "expert", "geodesic")}
HYBRIDS = ("hybrid", "hybrid+guided")
DEFAULT_OUT = f"{OUTPUT_ROOT}/compare_planners"


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="python -m lit_symplan compare-planners",
        description="Hybrid and classical planners, interleaved on the same problems.",
    )
    ap.add_argument("--ckpt", default=None, help="checkpoint of the hybrid's learned sampler")
    ap.add_argument(
        "--planners",
        nargs="+",
        default=None,
        help=f"planners to compare (default {' '.join(DEFAULT_PLANNERS['r3'])}; rigid: "
        f"{' '.join(DEFAULT_PLANNERS['se3'])})",
    )
    ap.add_argument("--domain", choices=DOMAINS, default=None,
                    help="the benchmark without --ckpt (a checkpoint's is its own state space)")
    ap.add_argument("--envs", default="250-299",
                    help="environments, a range or list such as 250-299 (default: the 50 held-out ones; "
                         "250..299 only)")
    ap.add_argument("--pairs", type=int, default=10, help="start-goal pairs per environment")
    ap.add_argument("--seed", type=int, default=0,
                    help="random seed of the planners (rng per query = (seed, query))")
    ap.add_argument("--steps", type=int, default=None,
                    help="the hybrid's integration steps (default: the checkpoint's hybrid_steps, else its "
                         "objective's steps)")
    ap.add_argument(
        "--precision",
        default="auto",
        choices=["auto", "32", "bf16"],
        help="the hybrid's network precision while sampling",
    )
    ap.add_argument("--device", default="cpu", help="torch device of the hybrid's sampler")
    ap.add_argument("--batch", type=int, default=1,
                    help="queries the hybrid plans together: its learned stage samples a block of this many "
                         "in one network call, each billed its share (default 1: one query at a time)")
    ap.add_argument("--out", default=DEFAULT_OUT, help=f"output directory (default {DEFAULT_OUT})")
    ap.add_argument("--no-progress", action="store_true", help="no progress bars (they go to stderr)")
    add_guidance_args(ap)
    add_hybrid_args(ap)
    return ap


def _check_names(args, guidance) -> None:
    """The checks of --planners, --ckpt and guidance that need no state space (one-line errors)."""
    names = args.planners or []
    if len(set(names)) != len(names):
        raise ValueError(f"--planners lists a planner twice: {names}")
    if "hybrid+guided" in names and guidance is None:
        raise ValueError("hybrid+guided needs --guidance-weight")
    if guidance is not None and "hybrid+guided" not in names:
        raise ValueError("--guidance-weight is for hybrid+guided: add it to --planners")
    if args.ckpt and args.planners is not None and not any(n in HYBRIDS for n in names):
        raise ValueError("--ckpt is the hybrid's: add hybrid to --planners")


def build_planners(args) -> tuple[dict, dict, object]:
    """-> ({name: planner}, {name: extra config}, the state space) for args.planners, in order
    (default: the space's ``DEFAULT_PLANNERS``)."""
    from ..planners import planners_for

    guidance = guidance_from_args(args)
    _check_names(args, guidance)
    sampler = None
    if args.ckpt:
        from ..presets import checkpoint_path
        args.ckpt = str(checkpoint_path(args.ckpt))       # a shipped checkpoint by name too
        from .. import Planner

        sampler = Planner.from_checkpoint(args.ckpt, map_location=args.device, precision=args.precision)
    space = space_from_args(args, sampler)
    known = planners_for(space)
    if args.planners is None:
        args.planners = list(DEFAULT_PLANNERS[space.name])
    unknown = [n for n in args.planners if n not in HYBRIDS and n not in known]
    if unknown:
        raise ValueError(f"unknown planner {unknown[0]!r}; choose from {sorted(known) + list(HYBRIDS)}")
    planners, extra = {}, {}
    for n in args.planners:
        if n in HYBRIDS:
            if sampler is None:
                raise ValueError("the hybrid planner needs --ckpt (the learned sampler of its first stage)")
            g = guidance if n == "hybrid+guided" else None
            planners[n] = hybrid_from_args(sampler, args, g)
            extra[n] = {
                "hybrid": planners[n].describe(),
                "precision": sampler.sample_precision,
                **({} if g is None else {"guidance": g.describe()}),
            }
        else:
            planners[n] = known[n]()
            extra[n] = {"precision": None}
    return planners, extra, space


def run(args) -> tuple[list[dict], Path]:
    from ..benchmark import parse_env_range, problems_hash
    from ..eval.metrics import summarize
    from ..eval.per_query import add_query_records
    from ..eval.planner_comparison import comparison_markdown, comparison_rows, evaluate_interleaved
    from ..eval.protocol import check_seen_envs, problem_set
    from ..eval.shape import results_shape
    from .evaluate import _checkpoint_meta, write_run

    envs = parse_env_range(args.envs)
    scenes_label = check_seen_envs(envs, allow=False)
    if args.pairs < 1 or (args.steps is not None and args.steps < 1):
        raise ValueError(f"--pairs and --steps must be positive, got {args.pairs}, {args.steps}")
    if args.batch < 1:
        raise ValueError(f"--batch must be >= 1 queries, got {args.batch}")
    planners, extra, space = build_planners(args)
    problems, scenes = problem_set(envs, args.pairs, space=space)
    out = Path(args.out)
    from ..data.lock import output_lock
    with output_lock(out, "compare-planners --out"):     # one comparison writes a directory at a time
        runs = evaluate_interleaved(planners, problems, scenes, seed=args.seed, progress=not args.no_progress,
                                    space=space, batch=args.batch)
        records = {}
        for n, (d, infos) in runs.items():
            m = summarize(d)
            m["shape"] = results_shape(d)
            m.update(
                cell=n,
                tags={"interleaved_with": list(planners)},
                config={
                    "envs": args.envs,
                    "pairs": args.pairs,
                    "samples": 1,
                    "steps": planners[n].steps if n in HYBRIDS else args.steps,
                    "seed": args.seed,
                    "clutter": None,
                    "chunk": 1,
                    "batch": args.batch if n in HYBRIDS else 1,
                    "pairs_from": "heldout_stream",
                    "scenes": scenes_label,
                    **extra[n],
                },
                problems_hash=problems_hash(problems),
            )
            if n in HYBRIDS:
                m.update(ckpt=str(args.ckpt), **_checkpoint_meta(args.ckpt))
            records[n] = add_query_records(m, d, infos)
            write_run(out / n, d, m, queries=records[n])
        rows = comparison_rows(records)
        table = comparison_markdown(rows)
        from ..data.shards import atomic_write_text  # torch (via Scene): not at --help
        atomic_write_text(out / "table.md", table + "\n")
        return rows, out


def main(argv=None, command: str = "compare-planners") -> int:
    args = build_parser().parse_args(argv)
    from ..eval.planner_comparison import comparison_markdown

    rows, out = run(args)
    print(comparison_markdown(rows))
    print(f"wrote {out}/<planner>/ and {out}/table.md", file=sys.stderr)
    return 0

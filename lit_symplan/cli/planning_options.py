"""Command-line options for cost guidance and the hybrid planner, shared by ``evaluate`` and
``compare-planners`` (the options and their checks live here, the commands only call them).

    --guidance-weight W [--guidance-schedule constant|linear|quadratic|decreasing]
        [--guidance-margin M] [--guidance-final-steps F] [--guidance-smoothing S] [--guidance-clip R]
        [--guidance-limits L [--guidance-limits-margin M]] [--guidance-self-contact]
        (objectives/guidance.py)
    --hybrid-samples N --hybrid-temperature T --hybrid-polish N --hybrid-select shortest|clearance
        --hybrid-repair K
        (planners/hybrid.py)
    --domain pointmass|rigid|arm   the state space of a run without a checkpoint (``space_from_args``)
"""

from __future__ import annotations

import argparse


def add_guidance_args(ap: argparse.ArgumentParser) -> None:
    from ..objectives.guidance import (
        DEFAULT_FINAL_STEPS,
        DEFAULT_LIMITS_MARGIN,
        DEFAULT_MARGIN,
        DEFAULT_SCHEDULE,
        DEFAULT_SMOOTHING,
        SCHEDULES,
    )

    g = ap.add_argument_group(
        "cost guidance (off unless --guidance-weight is given; never the paper's cells)"
    )
    g.add_argument(
        "--guidance-weight",
        type=float,
        default=None,
        metavar="W",
        help="add -W s(t) grad C(x) to the velocity at every step, C = collision hinge on the exact SDF "
             "at the robot's body points (any state space)",
    )
    g.add_argument(
        "--guidance-schedule",
        default=DEFAULT_SCHEDULE,
        choices=sorted(SCHEDULES),
        help=f"s(t) over flow time (default {DEFAULT_SCHEDULE})",
    )
    g.add_argument(
        "--guidance-margin",
        type=float,
        default=DEFAULT_MARGIN,
        help=f"the hinge is max(0, rho + margin - sdf) (default {DEFAULT_MARGIN})",
    )
    g.add_argument(
        "--guidance-final-steps",
        type=int,
        default=DEFAULT_FINAL_STEPS,
        metavar="F",
        help=f"guidance-only steps after the last Euler step, no network evaluation "
        f"(default {DEFAULT_FINAL_STEPS})",
    )
    g.add_argument(
        "--guidance-smoothing",
        type=float,
        default=DEFAULT_SMOOTHING,
        metavar="S",
        help="use the smoothed gradient (I + S A)^{-1} grad C, A the waypoints' second difference "
        f"(default {DEFAULT_SMOOTHING:g}; 0: the raw gradient)",
    )
    g.add_argument(
        "--guidance-clip",
        type=float,
        default=None,
        metavar="R",
        help="trust region: cap the correction's norm at each waypoint at R, so a step of dt moves a "
        "waypoint by at most dt R (default: off)",
    )
    g.add_argument(
        "--guidance-limits",
        type=float,
        default=0.0,
        metavar="L",
        help="add L x the hinge on leaving the joint limits (radians, at the waypoints) to the cost; "
        "the arm only (default 0: off)",
    )
    g.add_argument(
        "--guidance-limits-margin",
        type=float,
        default=DEFAULT_LIMITS_MARGIN,
        metavar="M",
        help=f"the limits hinge starts M radians inside each limit (default {DEFAULT_LIMITS_MARGIN:g})",
    )
    g.add_argument(
        "--guidance-self-contact",
        action="store_true",
        help="add the robot's self pairs (CHOMP's cost at eps = the margin) to the cost; the arm only "
        "(default: off)",
    )


def guidance_from_args(args):
    """A CollisionGuidance, or None when --guidance-weight was not given."""
    if args.guidance_weight is None:
        return None
    from ..objectives.guidance import CollisionGuidance

    return CollisionGuidance(
        weight=args.guidance_weight,
        schedule=args.guidance_schedule,
        margin=args.guidance_margin,
        final_steps=args.guidance_final_steps,
        smoothing=args.guidance_smoothing,
        clip=args.guidance_clip,
        limits=args.guidance_limits,
        limits_margin=args.guidance_limits_margin,
        self_contact=args.guidance_self_contact,
    )


def add_hybrid_args(ap: argparse.ArgumentParser) -> None:
    from ..planners.hybrid import SELECTIONS

    h = ap.add_argument_group("hybrid planner (--planner hybrid --ckpt C)")
    h.add_argument(
        "--hybrid-samples",
        type=int,
        default=None,
        metavar="N",
        help="learned samples drawn per query in one batch (default: the checkpoint's "
             "hybrid_samples, else 20)",
    )
    h.add_argument(
        "--hybrid-temperature",
        type=float,
        default=None,
        metavar="T",
        help="the learned stage's prior std times T (default: the checkpoint's hybrid_temperature, "
             "else 1, the prior the model was trained with)",
    )
    h.add_argument(
        "--hybrid-polish",
        type=int,
        default=None,
        metavar="N",
        help="N CHOMP iterations in the space's coordinates (planners.hybrid.default_polish for points, "
             "chomp_space.polish_for else) on a learned or repaired path, kept when free (default: the "
             "checkpoint's hybrid_polish, else 0)",
    )
    h.add_argument(
        "--hybrid-select",
        default="shortest",
        choices=list(SELECTIONS),
        help="which free sample to return (default shortest)",
    )
    h.add_argument(
        "--hybrid-repair",
        type=int,
        default=3,
        metavar="K",
        help="CHOMP warm starts from the K least-colliding samples when none is free (default 3)",
    )
    h.add_argument(
        "--hybrid-repair-stall",
        type=int,
        default=None,
        metavar="N",
        help="the point mass's repair gives up once its deepest penetration has not risen in N "
             "iterations (default: planners.hybrid.REPAIR_STALL, 75; 0: never)",
    )


def hybrid_from_args(sampler, args, guidance, steps: int | None = None):
    from ..planners.hybrid import Hybrid

    steps = args.steps if steps is None else steps
    return Hybrid(
        sampler,
        samples=args.hybrid_samples,
        steps=steps,
        select=args.hybrid_select,
        repair_from=args.hybrid_repair,
        guidance=guidance,
        temperature=args.hybrid_temperature,
        polish=args.hybrid_polish,
        repair_stall=getattr(args, "hybrid_repair_stall", None),
    )


DOMAINS = ("pointmass", "rigid", "arm")    # --domain: the benchmark a run without a checkpoint plans on


def space_from_args(args, planner=None):
    """The state space of a run: the checkpoint's (``planner.space``), else ``--domain``'s (the
    point mass by default); ValueError when --domain names another space than the checkpoint's."""
    from ..geometry import ArmJoints, Euclidean3, SE3Poses
    named = dict(zip(DOMAINS, (Euclidean3(), SE3Poses(), ArmJoints())))
    domain = getattr(args, "domain", None)
    if planner is None:
        return named[domain or "pointmass"]
    if domain is not None and named[domain] != planner.space:
        raise ValueError(f"--domain {domain}: checkpoint {args.ckpt} plans in {planner.space!r}")
    return planner.space


def check_what(args) -> str:
    """What an evaluate call runs: "recheck", "learned", "classical" or "hybrid"; a one-line
    ValueError for combinations that mean nothing (--ckpt with a classical planner, guidance
    without a learned sampler, nothing asked for)."""
    if args.recheck:
        if args.ckpt:
            raise ValueError("--recheck takes no --ckpt (it re-verifies a results file)")
        return "recheck"
    if args.planner is None:
        if not args.ckpt:
            raise ValueError("one of --ckpt, --planner or --recheck is required")
        return "learned"
    if args.planner == "hybrid":
        if not args.ckpt:
            raise ValueError("--planner hybrid needs --ckpt (the learned sampler of its first stage)")
        if getattr(args, "frame_averaging", None):
            raise ValueError("--frame-averaging is for --ckpt alone, not for --planner hybrid")
        return "hybrid"
    if args.ckpt:
        raise ValueError(f"--ckpt goes with --planner hybrid only, not with --planner {args.planner}")
    if args.guidance_weight is not None:
        raise ValueError(
            f"--guidance-weight needs a learned sampler (--ckpt, or --planner hybrid --ckpt), "
            f"not --planner {args.planner}"
        )
    return "classical"

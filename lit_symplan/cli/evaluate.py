"""`python -m lit_symplan evaluate`: the held-out protocol for a checkpoint or a classical planner.

    evaluate (--ckpt CKPT | --planner straight|rrt_connect|chomp|trajopt|expert
              | --planner hybrid --ckpt CKPT) [--guidance-weight W ...] [--hybrid-samples N ...]
             [--out DIR] [--envs 250-299] [--pairs 10] [--samples 20] [--steps 8 | 1,2,4,8,16,32] [--seed S]
             [--clutter N] [--chunk C] [--cell NAME] [--tag key=value ...] [--no-floors]
             [--seen-envs] [--training-pairs] [--precision auto|32|bf16] [--temperature T]
    evaluate --recheck DIR/results.npz      re-verify every free flag with the benchmark's rho,
                                            spacing and scenes (a file claiming others is refused)
    evaluate --domain rigid --planner geodesic|expert   the rigid body's floors (``eval.rigid``)

A checkpoint is evaluated in its own state space: one of the rigid body (poses, SE3Poses) on the
rigid held-out problems with the swept-body check (``eval.rigid``), without ``--domain``.

Writes DIR/results.npz (results.py schema) and DIR/metrics.json (metrics.summarize plus the
floors on the same problems, the run's configuration and the compute-matched numbers of
eval/compute_matched.py: exact best-of-N for N = 1..K, NFE per sample, the dense check's time),
and prints the table with the paper's numbers beside ours. ``--steps`` takes a list for a
learned planner: each step count is its own results file, the protocol's 8 (or, when 8 is not
listed, the first value) in DIR itself and every other in DIR/steps/<n>/, and DIR/metrics.json's
``nfe_curve`` lists them all (free rate, best-of-K and seconds against network evaluations).
``--envs`` takes environments 0..299, each once; one below 250 (a training or validation
environment) needs ``--seen-envs`` (``--training-pairs`` implies it), and such a run is
labelled ``config.scenes = "seen"`` and kept out of the held-out tables.
``--precision`` is the network's precision while sampling (``lit_symplan.precision``; "auto":
bf16 where the hardware runs it natively); ``config.precision`` records the one used.
``--planner hybrid --ckpt C`` runs ``planners.Hybrid`` around the checkpoint (learned samples,
CHOMP repair, expert fallback) and also writes DIR/queries.json (per query: the stage that
solved it, seconds, length, clearance, smoothness); ``--guidance-weight W`` turns on cost
guidance for a checkpoint's sampling or the hybrid's first stage (cli/planning_options.py).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..planners.ompl_rrt import MAX_ITERATIONS, SAFETY_TIMEOUT
from .planning_options import (
    add_guidance_args,
    add_hybrid_args,
    check_what,
    guidance_from_args,
    hybrid_from_args,
)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m lit_symplan evaluate",
                                 description="Evaluate a planner on the held-out problems (paper Sec. 4.1).")
    what = ap.add_mutually_exclusive_group()
    ap.add_argument("--ckpt", help="learned planner checkpoint (Planner.from_checkpoint); with --planner "
                                   "hybrid, the hybrid's sampler")
    what.add_argument("--planner", help="classical planner: straight, rrt_connect, chomp, trajopt, expert; "
                                        "or hybrid (needs --ckpt)")
    what.add_argument("--recheck", metavar="RESULTS", help="re-verify free flags of a results.npz and exit")
    ap.add_argument("--out", default=None, help="output directory (default results/<name>)")
    ap.add_argument("--envs", default="250-299",
                    help="held-out environments, e.g. 250-299 (0..299, each at most once)")
    ap.add_argument("--seen-envs", action="store_true",
                    help="allow training/validation environments (< 250) in --envs; the run is labelled "
                         "config.scenes = 'seen' and never shown as the held-out protocol")
    ap.add_argument("--pairs", type=int, default=10, help="start-goal pairs per environment")
    ap.add_argument("--samples", type=int, default=None, help="samples per query (learned 20, classical 1)")
    ap.add_argument("--steps", default="8",
                    help="integration steps (learned); a comma-separated list such as 1,2,4,8,16,32 "
                         "evaluates each (DIR/steps/<n>/, listed in metrics.json's nfe_curve)")
    ap.add_argument("--seed", type=int, default=0, help="sampling seed")
    ap.add_argument("--temperature", type=float, default=1.0,
                    help="a checkpoint's prior std times T while sampling (default 1, the trained prior; "
                         "< 1 starts nearer the straight line); recorded in metrics.json's config")
    ap.add_argument("--clutter", type=int, default=None, help="regenerate layouts with N obstacles")
    ap.add_argument("--training-pairs", action="store_true",
                    help="each environment's first --pairs training pairs (the ones generate stores, for "
                         "--pairs up to the dataset's pairs_per_env) "
                         "instead of held-out-stream pairs: how well a model fits what it trained on "
                         "(implies --seen-envs)")
    ap.add_argument("--chunk", type=int, default=1, help="environments per sample_batch call")
    ap.add_argument("--device", default="cpu", help="torch device for learned planners")
    ap.add_argument("--precision", default="auto", choices=["auto", "32", "bf16"],
                    help="network precision while sampling (learned): auto = bf16 autocast where the CPU "
                         "(AMX / AVX512-BF16) or GPU runs bf16 natively, else fp32")
    ap.add_argument("--cell", default=None, help="paper cell this run belongs to (default: planner name)")
    ap.add_argument("--tag", action="append", default=[], metavar="KEY=VALUE",
                    help="extra metadata stored in metrics.json (e.g. train_envs=60, run_seed=1)")
    ap.add_argument("--no-floors", action="store_true", help="skip the floors on the same problems")
    ap.add_argument("--no-residual", action="store_true",
                    help="skip the residual r (K=9, 32; SO(2) and SE(3)) and the scene-code spread (learned)")
    ap.add_argument("--frame-averaging", type=int, default=None, metavar="K",
                    help="average a reduced-frame checkpoint's field over K rolls at inference only "
                         "(paper eq. frame-averaging; the weights are unchanged)")
    ap.add_argument("--domain", choices=["pointmass", "rigid"], default=None,
                    help="which benchmark --planner runs on (a checkpoint's is its own state space)")
    ap.add_argument("--max-iterations", type=int, default=MAX_ITERATIONS,
                    help="rigid expert: RRT-Connect iterations per call (the budget)")
    ap.add_argument("--timeout", type=float, default=SAFETY_TIMEOUT,
                    help="rigid expert: wall-clock safety net per RRT-Connect call, seconds")
    ap.add_argument("--no-progress", action="store_true")
    add_guidance_args(ap)
    add_hybrid_args(ap)
    return ap


def _tags(items) -> dict:
    out = {}
    for it in items:
        if "=" not in it:
            raise ValueError(f"--tag expects KEY=VALUE, got {it!r}")
        k, v = it.split("=", 1)
        try:
            out[k] = json.loads(v)
        except json.JSONDecodeError:
            out[k] = v
    return out


def _checkpoint_meta(path: str) -> dict:
    """Epoch / global step stored by Lightning, when present (best effort, weights_only)."""
    from ..lightning.checkpoint import read_checkpoint
    try:
        ck = read_checkpoint(path)
    except (OSError, ValueError):   # metadata is optional; from_checkpoint reports real errors
        return {}
    return {k: int(ck[k]) for k in ("epoch", "global_step") if isinstance(ck, dict) and k in ck}


def diagnostics(planner, problems, scenes, seed: int = 0, clutter: int | None = None) -> dict:
    """Residual r on the flow states of the first 5 environments x 2 pairs, and the within-
    environment std of the scene code over all evaluated queries (residual.py, scene_code.py)."""
    from ..eval.residual import planner_residuals
    from ..eval.scene_code import scene_code_std
    envs = sorted({p.env_index for p in problems})[:5]
    pairs = min(2, sum(p.env_index == envs[0] for p in problems))
    res = planner_residuals(planner, envs=envs, pairs=pairs, steps=8, Ks=(9, 32), seed=seed, clutter=clutter)
    out = {"residual": res}
    if hasattr(planner, "field") and hasattr(planner.field, "scene_code") and pairs >= 2:
        sc = scene_code_std(planner.field, problems, scenes, dtype=planner.dtype, device=planner.device)
        out["scene_code_std"] = {k: sc[k] for k in ("mean", "max", "dim")}
    return out


def write_run(out: Path, d: dict, metrics: dict, queries: list | None = None) -> dict:
    """results.npz then metrics.json (which names the results' sha256), once nothing can fail any
    more; an older metrics.json goes first, so a crash in between never pairs it with new results.
    ``queries`` (per-query records, eval/per_query.py) go to queries.json before metrics.json."""
    from ..data.manifest import sha256_file
    from ..data.shards import atomic_write_json
    from ..eval.provenance import make_provenance
    from ..eval.results import save_results
    prov = make_provenance(d, metrics)              # read from the checkpoint, never from flags
    d, metrics = {**d, "provenance": prov}, {**metrics, "provenance": prov}
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.json").unlink(missing_ok=True)
    save_results(out / "results.npz", d)
    if queries is not None:
        atomic_write_json(out / "queries.json", queries)
    metrics = {**metrics, "results_sha256": sha256_file(out / "results.npz")}
    atomic_write_json(out / "metrics.json", metrics)
    return metrics


def _load_planner(args):
    """The checkpoint's planner, averaged over --frame-averaging K rolls when asked."""
    if not Path(args.ckpt).exists():
        raise FileNotFoundError(f"checkpoint {args.ckpt} does not exist")
    from .. import Planner
    planner = Planner.from_checkpoint(args.ckpt, map_location=args.device, precision=args.precision)
    planner.eval()
    if args.frame_averaging:
        from ..frames import FrameAveraging
        from ..models import VelocityField
        if args.frame_averaging < 2:
            raise ValueError(f"--frame-averaging needs K >= 2, got {args.frame_averaging}")
        planner.field = VelocityField(FrameAveraging(planner.field.frame, k=args.frame_averaging),
                                      planner.field.network)
        planner.name = f"{planner.name}+fa{args.frame_averaging}"
    return planner


def run(args) -> dict:
    from ..benchmark import parse_env_range, problems_hash
    from ..eval.compute_matched import compute_matched_metrics, main_steps, parse_steps
    from ..eval.floors import compute_floors
    from ..eval.metrics import summarize
    from ..eval.protocol import check_seen_envs, evaluate_classical, evaluate_sampler, problem_set
    from ..eval.results import validate_results

    hybrid = check_what(args) == "hybrid"
    guidance = guidance_from_args(args)
    planner = _load_planner(args) if args.ckpt else None
    if (hybrid or guidance is not None) and planner is not None and planner.space.name != "r3":
        raise ValueError(f"--planner hybrid and --guidance-weight are for the point mass, "
                         f"not {planner.space!r}")
    rigid = planner.space.name == "se3" if planner is not None else args.domain == "rigid"
    if args.domain is not None and rigid != (args.domain == "rigid"):
        raise ValueError(f"--domain {args.domain}: checkpoint {args.ckpt} plans in {planner.space!r}")
    if rigid:
        if args.temperature != 1.0:
            raise ValueError(f"--temperature {args.temperature:g} is for the point mass's evaluation, "
                             f"not the rigid body's")
        from ..eval.rigid import run as run_rigid
        steps_list = parse_steps(args.steps)
        if len(steps_list) > 1:
            raise ValueError(f"--steps {args.steps}: the rigid body's evaluation takes one step count")
        args.steps = steps_list[0]               # eval.rigid reads an int
        return run_rigid(args, planner)
    tags = _tags(args.tag)
    envs = parse_env_range(args.envs)
    scenes_label = check_seen_envs(envs, allow=args.seen_envs or args.training_pairs)
    for k in ("pairs", "chunk"):
        if getattr(args, k) < 1:
            raise ValueError(f"--{k} must be positive, got {getattr(args, k)}")
    steps_list = parse_steps(args.steps)
    steps = main_steps(steps_list)
    if len(steps_list) > 1 and not args.ckpt:
        raise ValueError(f"--steps {args.steps}: a list of step counts is for a learned planner (--ckpt); "
                         f"classical planners take no steps")
    if len(steps_list) > 1 and hybrid:
        raise ValueError(f"--steps {args.steps}: the hybrid planner takes one step count")
    problems, scenes = problem_set(envs, args.pairs, clutter=args.clutter, training=args.training_pairs)
    meta, infos, extra_config, queries = {}, None, {}, None
    learned = bool(args.ckpt) and not hybrid
    if args.temperature != 1.0:
        from ..objectives.prior import check_temperature
        check_temperature(args.temperature)
        if not learned:
            raise ValueError(f"--temperature {args.temperature:g} is for a checkpoint's sampling (--ckpt), "
                             f"not for --planner {args.planner}")
        extra_config["temperature"] = args.temperature
    if guidance is not None:
        extra_config["guidance"] = guidance.describe()
    if hybrid:
        planner = hybrid_from_args(planner, args, guidance, steps=steps)
        samples = 1 if args.samples is None else args.samples
        name, precision, infos = "hybrid", planner.sampler.sample_precision, []
        evals_per_step, by_steps = None, {}
        extra_config["hybrid"] = planner.describe()
        meta = {"ckpt": str(args.ckpt), **_checkpoint_meta(args.ckpt)}
        d = evaluate_classical(planner, problems, scenes, samples=samples, seed=args.seed,
                               progress=not args.no_progress, name=name, infos=infos)
    elif args.ckpt:
        samples = 20 if args.samples is None else args.samples
        name = getattr(planner, "name", None) or Path(args.ckpt).stem
        if guidance is not None:
            name = f"{name}+guided"
        if args.temperature != 1.0:
            name = f"{name}@T{args.temperature:g}"
        sample_kwargs = {**({} if guidance is None else {"guidance": guidance}),
                         **({} if args.temperature == 1.0 else {"temperature": args.temperature})}
        from ..eval.compute_matched import network_evals_per_step
        evals_per_step = network_evals_per_step(planner)
        by_steps = {}
        for s in [steps] + [s for s in steps_list if s != steps]:
            by_steps[s] = evaluate_sampler(planner, problems, scenes, samples=samples, steps=s,
                                           seed=args.seed, chunk=args.chunk,
                                           progress=not args.no_progress, name=name,
                                           sample_kwargs=sample_kwargs or None)
        d = by_steps[steps]
        from ..eval.callbacks import load_curve, load_epochs_to_level
        meta = {"ckpt": str(args.ckpt), **_checkpoint_meta(args.ckpt)}
        precision = planner.sample_precision
        curve, levels = load_curve(args.ckpt), load_epochs_to_level(args.ckpt)
        if curve:
            meta["history"] = curve
        if levels:
            meta["epochs_to_level"] = levels["reached"]
    else:
        from ..planners import PLANNERS
        if args.planner not in PLANNERS:
            raise ValueError(f"unknown planner {args.planner!r}; choose from {sorted(PLANNERS)}")
        samples = 1 if args.samples is None else args.samples
        name, precision, evals_per_step, by_steps = args.planner, None, None, {}
        d = evaluate_classical(PLANNERS[args.planner](), problems, scenes, samples=samples, seed=args.seed,
                               progress=not args.no_progress, name=name)
    out = Path(args.out) if args.out else Path("results") / (args.cell or name)
    from ..eval.shape import results_shape

    def describe(d, s):
        validate_results(d)
        m = summarize(d)
        m["shape"] = results_shape(d)            # how the samples fail: roughness, length, clearance
        m.update(compute_matched_metrics(d, s if learned else None, evals_per_step))
        m.update(cell=args.cell or name, tags=tags, **meta,
                 config={"envs": args.envs, "pairs": args.pairs, "samples": samples, "steps": s,
                         "seed": args.seed, "clutter": args.clutter, "chunk": args.chunk,
                         "precision": precision,
                         "pairs_from": "training" if args.training_pairs else "heldout_stream",
                         "scenes": scenes_label, **extra_config},
                 problems_hash=problems_hash(problems))
        return m

    metrics = describe(d, steps)
    if infos is not None:
        from ..eval.per_query import add_query_records
        queries = add_query_records(metrics, d, infos)
    if len(steps_list) > 1:
        from ..eval.compute_matched import nfe_entry
        curve = []
        for s in sorted(steps_list):
            if s == steps:
                curve.append(nfe_entry(metrics, s, "."))
                continue
            sub = describe(by_steps[s], s)
            sub["steps_of"] = ".."               # a point of the parent run's nfe_curve
            write_run(out / "steps" / str(s), by_steps[s], sub)
            curve.append(nfe_entry(sub, s, f"steps/{s}"))
        metrics["nfe_curve"] = curve
    if learned and not args.no_residual:
        metrics.update(diagnostics(planner, problems, scenes, seed=args.seed, clutter=args.clutter))
    if not args.no_floors:
        metrics["floors"] = compute_floors(problems, scenes, samples=samples if learned else 20,
                                           seed=args.seed)
    metrics = write_run(out, d, metrics, queries=queries)
    metrics["out"] = str(out)
    return metrics


def main(argv=None, command: str = "evaluate") -> int:
    args = build_parser().parse_args(argv)
    if check_what(args) == "recheck":
        from ..eval.results import load_benchmark_results, recheck
        rep = recheck(load_benchmark_results(args.recheck))
        print(f"{args.recheck}: {rep['samples']} samples, {rep['free_mismatch']} free flags differ, "
              f"{rep['solved_mismatch']} unsolved flags the file cannot back, "
              f"max |clearance error| {rep['max_clearance_error']:.2e} -> "
              f"{'OK' if rep['ok'] else 'MISMATCH'}")
        return 0 if rep["ok"] else 1
    from ..eval.table import floors_table
    metrics = run(args)
    if metrics.get("domain") == "rigid":
        print(json.dumps({k: v for k, v in metrics.items() if k != "out"}, indent=1))
        print(f"wrote {metrics['out']}/results.npz and metrics.json", file=sys.stderr)
        return 0
    print(floors_table([metrics]))
    for r in metrics.get("residual", []):
        print(f"residual {r['action']} K={r['K']}: r = {r['r']:.4f}, budget share {r['budget_share']:.2e} "
              f"({r['states']} flow states)")
    if "scene_code_std" in metrics:
        print(f"within-environment std of the scene code: {metrics['scene_code_std']['mean']:.6f}")
    print(f"wrote {metrics['out']}/results.npz and metrics.json", file=sys.stderr)
    return 0

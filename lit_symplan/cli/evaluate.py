"""`python -m lit_symplan evaluate`: the held-out protocol for a checkpoint or a classical planner.

    evaluate (--ckpt CKPT | --planner straight|rrt_connect|chomp|trajopt|expert
              | --planner hybrid --ckpt CKPT) [--guidance-weight W ...] [--hybrid-samples N ...]
             [--out DIR] [--envs 250-299] [--pairs 10] [--samples 20] [--steps 8 | 1,2,4,8,16,32] [--seed S]
             [--clutter N] [--chunk C] [--cell NAME] [--tag key=value ...] [--no-floors]
             [--seen-envs] [--training-pairs] [--precision auto|32|bf16] [--temperature T]
    evaluate --recheck DIR/results.npz      re-verify every free flag with the benchmark's rho,
                                            spacing and scenes (a file claiming others is refused)
    evaluate --domain rigid --planner geodesic|expert   the rigid body's classical planners
    evaluate --domain arm --planner straight|chomp|expert   the Panda's (docs/arm.md)

Every run goes through the one protocol (``eval.protocol``) in its state space: a checkpoint's
own (the rigid body's poses, ``SE3Poses``: its held-out problems and the swept-body check,
without ``--domain``; the arm's joint angles, ``ArmJoints``), else ``--domain`` (point mass by
default), whose classical planners ``planners.planners_for`` names (rigid: ``geodesic``, the
floor, and ``expert``, the SE(3) expert; arm: ``straight``, ``chomp`` and ``expert``, the
joint-space expert; both experts with ``--max-iterations`` / ``--timeout``).

Writes DIR/results.npz (DIR: --out, default outputs/<cell or planner name>; results.py schema)
and DIR/metrics.json (metrics.summarize plus the floors on the same problems, the run's
configuration and the compute-matched numbers of eval/compute_matched.py: exact best-of-N for
N = 1..K, NFE per sample, the dense check's time), and prints the table with the paper's numbers
beside ours. ``--steps`` takes a list for a
learned planner: each step count is its own results file, the protocol's 8 (or, when 8 is not
listed, the first value) in DIR itself and every other in DIR/steps/<n>/, and DIR/metrics.json's
``nfe_curve`` lists them all (free rate, best-of-K and seconds against network evaluations).
``--envs`` takes environments 0..299, each once; one below 250 (a training or validation
environment) needs ``--seen-envs`` (``--training-pairs`` implies it), and such a run is
labelled ``config.scenes = "seen"`` and kept out of the held-out tables.
``--precision`` is the network's precision while sampling (``lit_symplan.precision``; "auto":
bf16 where the hardware runs it natively); ``config.precision`` records the one used.
``--planner hybrid --ckpt C`` runs ``planners.Hybrid`` around the checkpoint (learned samples,
CHOMP repair in the space's coordinates, the space's expert as fallback) and also writes
DIR/queries.json (per query: the stage that solved it, seconds, length, clearance, roughness);
``--guidance-weight W`` turns on cost guidance for a checkpoint's sampling or the hybrid's first
stage (cli/planning_options.py; every state space: the hinge at the robot's body points).
"""
from __future__ import annotations

import argparse
import contextlib
import json
import shutil
import sys
from dataclasses import dataclass, field
from pathlib import Path

from ..planners.ompl_rrt import MAX_ITERATIONS, SAFETY_TIMEOUT
from .main import OUTPUT_ROOT
from .planning_options import (
    DOMAINS,
    add_guidance_args,
    add_hybrid_args,
    check_what,
    guidance_from_args,
    hybrid_from_args,
    space_from_args,
)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m lit_symplan evaluate",
                                 description="Evaluate a planner on the held-out problems (paper Sec. 4.1).")
    what = ap.add_mutually_exclusive_group()
    ap.add_argument("--ckpt", help="learned planner checkpoint (Planner.from_checkpoint), a file or a "
                                   "shipped one by name (best_cpu); with --planner hybrid, the hybrid's "
                                   "sampler")
    what.add_argument("--planner", help="classical planner: straight, rrt_connect, chomp, trajopt, expert; "
                                        "or hybrid (needs --ckpt)")
    what.add_argument("--recheck", metavar="RESULTS", help="re-verify free flags of a results.npz and exit")
    ap.add_argument("--out", default=None,
                    help=f"output directory (default {OUTPUT_ROOT}/<name>: --cell, else the planner's name)")
    ap.add_argument("--envs", default="250-299",
                    help="environments, a range or list such as 250-299 (default: the 50 held-out ones; "
                         "0..299, each at most once)")
    ap.add_argument("--seen-envs", action="store_true",
                    help="allow training/validation environments (< 250) in --envs; the run is labelled "
                         "config.scenes = 'seen' and never shown as the held-out protocol")
    ap.add_argument("--pairs", type=int, default=10, help="start-goal pairs per environment")
    ap.add_argument("--samples", type=int, default=None, help="samples per query (learned 20, classical 1)")
    ap.add_argument("--steps", default="8",
                    help="integration steps (learned); a comma-separated list such as 1,2,4,8,16,32 "
                         "evaluates each (DIR/steps/<n>/, listed in metrics.json's nfe_curve)")
    ap.add_argument("--seed", type=int, default=0, help="random seed of the planners' sampling")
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
                    help="skip the residual r (K=9, 32; SO(2) and SE(3)) and the scene-code spread (learned; "
                         "measured for point-mass checkpoints only)")
    ap.add_argument("--frame-averaging", type=int, default=None, metavar="K",
                    help="average a reduced-frame checkpoint's field over K rolls at inference only "
                         "(paper eq. frame-averaging; the weights are unchanged)")
    ap.add_argument("--domain", choices=DOMAINS, default=None,
                    help="which benchmark --planner runs on (a checkpoint's is its own state space)")
    ap.add_argument("--max-iterations", type=int, default=MAX_ITERATIONS,
                    help="rigid / arm expert: RRT-Connect iterations per call (the budget)")
    ap.add_argument("--timeout", type=float, default=SAFETY_TIMEOUT,
                    help="rigid / arm expert: wall-clock safety net per RRT-Connect call, seconds")
    ap.add_argument("--no-progress", action="store_true", help="no progress bars (they go to stderr)")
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
    from ..lightning.checkpoint_file import read_checkpoint
    try:
        ck = read_checkpoint(path)
    except (OSError, ValueError):   # metadata is optional; from_checkpoint reports real errors
        return {}
    return {k: int(ck[k]) for k in ("epoch", "global_step") if isinstance(ck, dict) and k in ck}


def diagnostics(planner, problems, scenes, seed: int = 0, clutter: int | None = None,
                progress: bool = False) -> dict:
    """Residual r on the flow states of the first 5 environments x 2 pairs, and the within-
    environment std of the scene code over all evaluated queries (residual.py, scene_code.py)."""
    from ..eval.residual import planner_residuals
    from ..eval.scene_code import scene_code_std
    envs = sorted({p.env_index for p in problems})[:5]
    pairs = min(2, sum(p.env_index == envs[0] for p in problems))
    res = planner_residuals(planner, envs=envs, pairs=pairs, steps=8, Ks=(9, 32), seed=seed, clutter=clutter,
                            progress=progress)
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


@dataclass
class Evaluation:
    """What one planner's run produced, before metrics: the results of the main step count (and
    of every other in ``by_steps``) and what metrics.json records about how they were made."""
    d: dict
    name: str
    samples: int
    precision: str | None = None
    learned: bool = False
    evals_per_step: int | None = None
    by_steps: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)
    config: dict = field(default_factory=dict)
    infos: list | None = None


def _check_args(args, what: str, space, steps_list) -> None:
    for k in ("pairs", "chunk"):
        if getattr(args, k) < 1:
            raise ValueError(f"--{k} must be positive, got {getattr(args, k)}")
    if len(steps_list) > 1 and what != "learned":
        raise ValueError(f"--steps {args.steps}: a list of step counts is for a learned planner (--ckpt) "
                         f"alone, not for --planner {args.planner}")
    if args.temperature != 1.0:
        from ..objectives.prior import check_temperature
        check_temperature(args.temperature)
        if what != "learned":
            raise ValueError(f"--temperature {args.temperature:g} is for a checkpoint's sampling (--ckpt), "
                             f"not for --planner {args.planner}")


def _checkpoint_record(args) -> dict:
    return {"ckpt": str(args.ckpt), **_checkpoint_meta(args.ckpt)}


def _run_learned(args, planner, space, problems, scenes, steps, steps_list) -> Evaluation:
    """A checkpoint's samples at each step count (the main one first)."""
    from ..eval.callbacks import load_curve, load_epochs_to_level
    from ..eval.compute_matched import network_evals_per_step
    from ..eval.protocol import evaluate_sampler
    guidance = guidance_from_args(args)
    name = getattr(planner, "name", None) or Path(args.ckpt).stem
    name += "" if guidance is None else "+guided"
    name += "" if args.temperature == 1.0 else f"@T{args.temperature:g}"
    kw = {**({} if guidance is None else {"guidance": guidance}),
          **({} if args.temperature == 1.0 else {"temperature": args.temperature})}
    samples = 20 if args.samples is None else args.samples
    by_steps = {s: evaluate_sampler(planner, problems, scenes, samples=samples, steps=s, seed=args.seed,
                                    chunk=args.chunk, progress=not args.no_progress, name=name,
                                    sample_kwargs=kw or None, space=space)
                for s in [steps] + [s for s in steps_list if s != steps]}
    meta = _checkpoint_record(args)
    curve, levels = load_curve(args.ckpt), load_epochs_to_level(args.ckpt)
    if curve:
        meta["history"] = curve
    if levels:
        meta["epochs_to_level"] = levels["reached"]
    config = {**({} if args.temperature == 1.0 else {"temperature": args.temperature}),
              **({} if guidance is None else {"guidance": guidance.describe()})}
    return Evaluation(by_steps[steps], name, samples, planner.sample_precision, True,
                      network_evals_per_step(planner), by_steps, meta, config)


def _run_hybrid(args, planner, space, problems, scenes, steps, steps_list) -> Evaluation:
    """``planners.Hybrid`` around the checkpoint, one plan per query and sample."""
    from ..eval.protocol import evaluate_classical
    guidance = guidance_from_args(args)
    hybrid = hybrid_from_args(planner, args, guidance, steps=steps)
    samples, infos = 1 if args.samples is None else args.samples, []
    d = evaluate_classical(hybrid, problems, scenes, samples=samples, seed=args.seed,
                           progress=not args.no_progress, name="hybrid", infos=infos, space=space)
    config = {"hybrid": hybrid.describe(), **({} if guidance is None else {"guidance": guidance.describe()})}
    return Evaluation(d, "hybrid", samples, hybrid.sampler.sample_precision, meta=_checkpoint_record(args),
                      config=config, infos=infos)


def _run_classical(args, planner, space, problems, scenes, steps, steps_list) -> Evaluation:
    """One of the space's classical planners (``planners.planners_for``)."""
    from ..eval.protocol import evaluate_classical
    from ..planners import planners_for
    known = planners_for(space)
    if args.planner not in known:
        raise ValueError(f"unknown planner {args.planner!r} for {space!r}; choose from {sorted(known)}")
    budget = {"max_iterations": args.max_iterations, "timeout": args.timeout}
    planner = known[args.planner](**budget) if args.planner == "expert" and space.name != "r3" else \
        known[args.planner]()
    samples = 1 if args.samples is None else args.samples
    d = evaluate_classical(planner, problems, scenes, samples=samples, seed=args.seed,
                           progress=not args.no_progress, name=args.planner, space=space)
    return Evaluation(d, args.planner, samples)


RUNNERS = {"learned": _run_learned, "hybrid": _run_hybrid, "classical": _run_classical}


def _describe(args, ev: Evaluation, d, steps: int, problems, scenes_label: str, tags: dict) -> dict:
    """metrics.json of one results mapping: summary, shape, compute-matched numbers, config."""
    from ..benchmark import problems_hash
    from ..eval.compute_matched import compute_matched_metrics
    from ..eval.metrics import summarize
    from ..eval.results import validate_results
    from ..eval.shape import results_shape
    validate_results(d)
    m = summarize(d)
    m["shape"] = results_shape(d)            # how the samples fail: roughness, length, clearance
    m.update(compute_matched_metrics(d, steps if ev.learned else None, ev.evals_per_step))
    m.update(cell=args.cell or ev.name, tags=tags, **ev.meta,
             config={"envs": args.envs, "pairs": args.pairs, "samples": ev.samples, "steps": steps,
                     "seed": args.seed, "clutter": args.clutter, "chunk": args.chunk,
                     "precision": ev.precision,
                     "pairs_from": "training" if args.training_pairs else "heldout_stream",
                     "scenes": scenes_label, **ev.config},
             problems_hash=problems_hash(problems))
    return m


def _nfe_curve(args, ev, metrics, steps, steps_list, out, describe) -> list:
    """Write each other step count's run to DIR/steps/<n>/ -> metrics.json's nfe_curve."""
    from ..eval.compute_matched import nfe_entry
    curve = []
    for s in sorted(steps_list):
        if s == steps:
            curve.append(nfe_entry(metrics, s, "."))
            continue
        sub = describe(ev.by_steps[s], s)
        sub["steps_of"] = ".."               # a point of the parent run's nfe_curve
        write_run(out / "steps" / str(s), ev.by_steps[s], sub)
        curve.append(nfe_entry(sub, s, f"steps/{s}"))
    return curve


@contextlib.contextmanager
def _locked_out(out: Path):
    """Hold ``out``'s output lock (``data.lock``): a second evaluate on it is refused in one line
    instead of overwriting the first. A run that fails leaves no directory it created behind."""
    from ..data.lock import LOCK_NAME, output_lock
    created = not out.exists()
    try:
        with output_lock(out, "evaluate --out"):
            yield out
    except BaseException:
        if created and out.is_dir() and [p.name for p in out.iterdir()] == [LOCK_NAME]:
            shutil.rmtree(out, ignore_errors=True)
        raise


def run(args) -> dict:
    """evaluate: choose what runs (``check_what``) and in which state space, run it on the space's
    problems through the one protocol, then write results.npz and metrics.json, holding the
    output directory's lock (for the whole run when ``--out`` is given, else from when the
    default ``outputs/<name>`` is known)."""
    if args.out:
        with _locked_out(Path(args.out)):
            return _run(args, locked=True)
    return _run(args, locked=False)


def _run(args, locked: bool) -> dict:
    from ..benchmark import parse_env_range
    from ..eval.compute_matched import main_steps, parse_steps
    from ..eval.protocol import check_seen_envs, problem_set

    what = check_what(args)
    if args.cell is not None and not args.out:      # the default --out is a folder under the root
        _default_out(args, "")
    if args.ckpt:                         # a shipped checkpoint by name (best_cpu) too; recorded resolved
        from ..presets import checkpoint_path
        args.ckpt = str(checkpoint_path(args.ckpt))
    planner = _load_planner(args) if args.ckpt else None
    if not args.out and args.cell is None and what == "learned":
        _default_out(args, planner.name)            # the checkpoint names the folder: refused early
    space = space_from_args(args, planner)
    steps_list = parse_steps(args.steps)
    steps = main_steps(steps_list)
    _check_args(args, what, space, steps_list)
    tags = _tags(args.tag)
    envs = parse_env_range(args.envs)
    scenes_label = check_seen_envs(envs, allow=args.seen_envs or args.training_pairs)
    problems, scenes = problem_set(envs, args.pairs, clutter=args.clutter, training=args.training_pairs,
                                   space=space)
    ev = RUNNERS[what](args, planner, space, problems, scenes, steps, steps_list)
    out = Path(args.out) if args.out else _default_out(args, ev.name)

    def describe(d, s):
        return _describe(args, ev, d, s, problems, scenes_label, tags)

    with contextlib.nullcontext() if locked else _locked_out(out):
        return _write(args, ev, out, describe, planner, space, problems, scenes, steps, steps_list)


def _default_out(args, name: str) -> Path:
    """outputs/<--cell, else the planner's name>: one plain folder name under the root (a
    checkpoint's recorded name is the file's say, so ``../x`` or ``/abs`` is refused, not followed)."""
    from ..data.paths import plain_name
    what = "--cell" if args.cell is not None else "the planner's name (from its checkpoint)"
    folder = plain_name(args.cell if args.cell is not None else name,
                        f"{what}, the default --out's folder name (give --out or --cell),")
    return Path(OUTPUT_ROOT) / folder


def _write(args, ev, out, describe, planner, space, problems, scenes, steps, steps_list) -> dict:
    """The diagnostics, the floors and every results file of one evaluation under ``out``."""
    from ..eval.floors import compute_floors
    metrics = describe(ev.d, steps)
    queries = None
    if ev.infos is not None:
        from ..eval.per_query import add_query_records
        queries = add_query_records(metrics, ev.d, ev.infos)
    if len(steps_list) > 1:
        metrics["nfe_curve"] = _nfe_curve(args, ev, metrics, steps, steps_list, out, describe)
    if ev.learned and not args.no_residual and space.name == "r3":   # flow_states step x + v: points only
        metrics.update(diagnostics(planner, problems, scenes, seed=args.seed, clutter=args.clutter,
                                   progress=not args.no_progress))
    if not args.no_floors:
        metrics["floors"] = compute_floors(problems, scenes, samples=ev.samples if ev.learned else 20,
                                           seed=args.seed, space=space, progress=not args.no_progress)
    metrics = write_run(out, ev.d, metrics, queries=queries)
    metrics["out"] = str(out)
    return metrics


def main(argv=None, command: str = "evaluate") -> int:
    args = build_parser().parse_args(argv)
    from .parent_watch import watch_parent
    watch_parent()                               # a sweep's evaluation dies with its sweep
    if check_what(args) == "recheck":
        from ..eval.results import load_benchmark_results, recheck, recheck_summary
        rep = recheck(load_benchmark_results(args.recheck), name=str(args.recheck))
        print(f"{args.recheck}: {recheck_summary(rep)} -> {'OK' if rep['ok'] else 'MISMATCH'}")
        return 0 if rep["ok"] else 1
    from ..report.table import floors_table
    metrics = run(args)
    print(floors_table([metrics]))
    for r in metrics.get("residual", []):
        print(f"residual {r['action']} K={r['K']}: r = {r['r']:.4f}, budget share {r['budget_share']:.2e} "
              f"({r['states']} flow states)")
    if "scene_code_std" in metrics:
        print(f"within-environment std of the scene code: {metrics['scene_code_std']['mean']:.6f}")
    print(f"wrote {metrics['out']}/results.npz and metrics.json", file=sys.stderr)
    return 0

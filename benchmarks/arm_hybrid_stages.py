"""Where the arm hybrid's time goes: the trained, guided hybrid planning blocks of queries the way
``compare-planners --batch B`` does (``Hybrid.plan_batch``: one sampling call a block), split into
its stages, beside the arm expert's stages on the same queries, the two interleaved block by block
in one process (the order alternating).

    OMP_NUM_THREADS=1 python benchmarks/arm_hybrid_stages.py --ckpt <arm ckpt> --envs 250-251 --pairs 10 \\
        --batch 10 --samples 8 --guidance-weight 1 [--guidance-final-steps F] [--steps S] [--seen-envs] \\
        [--json out.json]

The stages are ``one_query_stages.py``'s (each timed exclusively by wrapping the planners' own
functions, wall and thread CPU), with guidance added: "guidance" is the guidance's gradient
(``CostGuidance.gradient_in``: the arm's forward kinematics, sphere costs and pull-back at the
waypoints and midpoints, every Euler step and every final guidance-only step), out of the
sampling it is called from. A block's sampling stages are shared by its queries: the per-query
rows are means (a block's stage time over its queries); the totals' medians are of each query's
``PlanResult.seconds`` (the hybrid's: its share of the block's sampling plus its own stages, as
``compare-planners`` bills it). ``--seen-envs`` allows training/validation environments (to
choose settings outside the held-out protocol).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from one_query_stages import (  # noqa: E402
    HYBRID_STAGES,
    StageClock,
    instrument_expert,
    instrument_hybrid,
)

from lit_symplan.benchmark.problems import parse_env_range  # noqa: E402
from lit_symplan.eval.protocol import check_seen_envs, device_name, problem_set, warm_up_planner  # noqa: E402
from lit_symplan.planners.experts import expert_for  # noqa: E402
from lit_symplan.planners.hybrid import Hybrid  # noqa: E402

STAGES = (*HYBRID_STAGES[:-1], "guidance", HYBRID_STAGES[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ckpt", required=True, help="the arm hybrid's checkpoint")
    ap.add_argument("--envs", default="250-251", help="environments, e.g. 250-254")
    ap.add_argument("--pairs", type=int, default=10, help="start-goal pairs per environment")
    ap.add_argument("--seen-envs", action="store_true", help="allow training/validation environments")
    ap.add_argument("--batch", type=int, default=10,
                    help="queries a sampling call (compare-planners --batch)")
    ap.add_argument("--samples", type=int, default=8, help="the hybrid's samples")
    ap.add_argument("--steps", type=int, default=None, help="the hybrid's steps (default: recorded)")
    ap.add_argument("--repair", type=int, default=3, help="the hybrid's repair_from")
    ap.add_argument("--guidance-weight", type=float, default=None, help="guidance weight (default: none)")
    ap.add_argument("--guidance-final-steps", type=int, default=None, help="guidance-only final steps")
    ap.add_argument("--no-expert", action="store_true", help="time the hybrid alone")
    ap.add_argument("--json", type=Path, default=None, help="write the rows and per-query records here")
    a = ap.parse_args(argv)
    torch.set_num_threads(1)
    envs = parse_env_range(a.envs)
    label = check_seen_envs(envs, allow=a.seen_envs)
    guidance = None
    if a.guidance_weight is not None:
        from lit_symplan.objectives.guidance import DEFAULT_FINAL_STEPS, CollisionGuidance
        final = DEFAULT_FINAL_STEPS if a.guidance_final_steps is None else a.guidance_final_steps
        guidance = CollisionGuidance(weight=a.guidance_weight, final_steps=final)
    h = Hybrid.from_checkpoint(a.ckpt, samples=a.samples, steps=a.steps, repair_from=a.repair,
                               guidance=guidance)
    ex = expert_for(h.space)
    problems, scenes = problem_set(envs=envs, pairs=a.pairs, space=h.space)
    p0 = problems[0]
    for pl in (h, ex):
        warm_up_planner(pl, scenes[p0.env_index], p0)
    clock = StageClock()
    instrument_hybrid(h, clock)
    clock.patch(h, "plan_batch", "bookkeeping")                  # the blocks' own code
    clock.patch(h.sampler, "sample_batch", "sampling set-up")
    if guidance is not None:
        clock.patch(guidance, "gradient_in", "guidance")
    expert_stages = instrument_expert(ex, clock)
    planners = {"hybrid": h} if a.no_expert else {"hybrid": h, "expert": ex}
    stage_sum = {n: defaultdict(lambda: np.zeros(2)) for n in planners}
    records = {n: [] for n in planners}
    load0 = os.getloadavg()
    for b, lo in enumerate(range(0, len(problems), a.batch)):
        block = list(range(lo, min(lo + a.batch, len(problems))))
        names = list(planners)
        order = names[b % len(names):] + names[:b % len(names)]
        for n in order:
            rngs = [np.random.default_rng([0, q]) for q in block]
            clock.take()
            if n == "hybrid":
                ps = [problems[q] for q in block]
                res = h.plan_batch([scenes[p.env_index] for p in ps], np.stack([p.start for p in ps]),
                                   np.stack([p.goal for p in ps]), rngs)
            else:
                res = [ex.plan(scenes[problems[q].env_index], problems[q].start, problems[q].goal, r)
                       for q, r in zip(block, rngs)]
            for s, v in clock.take().items():
                stage_sum[n][s] += v
            for q, r in zip(block, res):
                p = problems[q]
                records[n].append({"env": p.env_index, "pair": int(p.pair_index), "solved": bool(r.success),
                                   "seconds": float(r.seconds), "stage": r.info.get("stage"),
                                   "learned_free": r.info.get("learned_free"),
                                   "stage_seconds": r.info.get("stage_seconds"),
                                   "length": r.info.get("length"), "clearance": r.info.get("clearance")})
    load1 = os.getloadavg()
    Q = len(problems)
    print(f"{device_name('cpu')}; load average {load0[0]:.1f} at the start, {load1[0]:.1f} at the end; "
          f"{Q} queries ({label} envs {a.envs} x {a.pairs}), blocks of {a.batch}; hybrid {a.ckpt} "
          f"({h.samples} x {h.steps}, repair_from {h.repair_from}, guidance "
          f"{None if guidance is None else guidance.describe()})\n")
    for n in planners:
        secs = np.array([r["seconds"] for r in records[n]])
        solved = np.array([r["solved"] for r in records[n]])
        stages = STAGES if n == "hybrid" else expert_stages
        print(f"| {n} stage | wall ms / query (mean) | CPU ms / query (mean) | share of CPU |")
        print("|---|---|---|---|")
        total_cpu = sum(stage_sum[n][s][1] for s in stage_sum[n])
        for s in stages:
            if s in stage_sum[n]:
                w, c = stage_sum[n][s] * 1e3 / Q
                print(f"| {s} | {w:.1f} | {c:.1f} | {stage_sum[n][s][1] / total_cpu:.0%} |")
        print(f"| **total** | median {np.median(secs) * 1e3:.1f} / mean {secs.mean() * 1e3:.1f} | | |")
        by = defaultdict(int)
        for r in records[n]:
            by[r["stage"]] += 1
        print(f"\n{n}: solved {solved.mean():.1%}, by stage {dict(by)}\n")
    if "expert" in planners:
        hs = np.array([r["seconds"] for r in records["hybrid"]])
        es = np.array([r["seconds"] for r in records["expert"]])
        print(f"median ratio hybrid / expert {np.median(hs) / np.median(es):.2f}x, mean ratio "
              f"{hs.mean() / es.mean():.2f}x")
    if a.json:
        a.json.write_text(json.dumps({"stages": {n: {s: v.tolist() for s, v in d.items()}
                                                 for n, d in stage_sum.items()},
                                      "records": records, "load": [load0[0], load1[0]]}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

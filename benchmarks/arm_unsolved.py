"""Restarts and larger budgets for the held-out arm problems the expert leaves unsolved.

    python benchmarks/arm_unsolved.py DIR/arm_expert.jsonl --out DIR2 [--seeds 1-4] [--max-iterations 30000]
    python benchmarks/arm_unsolved.py --problems 290/6 297/4 --planner BKPIECE1 --range 0.3 \
        --max-iterations 50000 --seeds 12345 --out DIR2

Reads the failures of ``benchmarks/arm_benchmark.py``'s log and plans each again with the expert
(``ArmExpert``, the benchmark's settings but the budget), seed by seed across the problems: seed 0
is the benchmark's own rng (``default_rng([env, pair])``: with the same budget it repeats the
failure, with a larger one it is what a full run at that budget gives), seed s > 0 a fresh one
(``default_rng([env, pair, s])``). A problem stops at its first solution. Each try is appended to
DIR2/arm_unsolved.jsonl (with its path when solved) and skipped when the command is run again;
prints a summary per problem. Progress on stderr.

``--planner`` (one of ``ompl_rrt.PLANNERS``) instead runs that one OMPL planner on the expert's
checks (``ArmExpert.context``: the same margin rule and continuous edge check) with each seed as
OMPL's own seed, no restarts, no escalation: the single-planner solves docs/arm.md reports. A
solution counts when its ends are the problem's exactly and the polyline is free under the dense
check (``arm_clearance``), re-derived here. ``--problems`` names the problems (env/pair) instead of
a benchmark log.
"""
import argparse
import json
import os
import sys
import time

import numpy as np

from lit_symplan.benchmark.streams import heldout_problem_named, heldout_problems_for, scene_for
from lit_symplan.geometry.arm_collision import arm_clearance, configuration_clearance
from lit_symplan.geometry.spaces import space_named
from lit_symplan.planners.arm_expert import ArmExpert
from lit_symplan.planners.ompl_rrt import PLANNERS


def parse_seeds(spec: str) -> list[int]:
    """"1-4", "12345" or "1,5,9" -> the seeds (non-negative ints), with a one-line error."""
    out = []
    try:
        for part in str(spec).split(","):
            lo, _, hi = part.partition("-")
            out += list(range(int(lo), int(hi or lo) + 1))
    except ValueError:
        raise ValueError(f"seeds {spec!r} are not like 1-4, 12345 or 1,5,9") from None
    if not out or min(out) < 0:
        raise ValueError(f"seeds {spec!r} name no seed >= 0")
    return out


def one_planner(expert: ArmExpert, scene, problem, planner: str, seed: int, range_):
    """One solve of ``planner`` on the expert's checks, OMPL seeded with ``seed`` -> (success, reason,
    seconds, polyline or None); success re-derived from the polyline (ends exact, free)."""
    t0 = time.perf_counter()
    ends = configuration_clearance(np.stack([problem.start, problem.goal]), scene)
    ctx = expert.context(scene, float(min(expert.margin, ends.min())))
    X, status = ctx.solve(problem.start, problem.goal, seed, expert.max_iterations, expert.timeout, range_,
                          expert.shortcut_rounds, planner)
    if X is None:
        return False, status, time.perf_counter() - t0, None
    X = np.asarray(X, dtype=np.float64)
    exact = bool(np.array_equal(X[0], problem.start) and np.array_equal(X[-1], problem.goal))
    clr = float(arm_clearance(X, scene))
    ok = exact and clr >= 0
    why = "" if ok else ("ends not the problem's" if not exact else f"polyline collides ({clr:.4f} m)")
    return ok, why, time.perf_counter() - t0, X


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log", nargs="?", help="arm_expert.jsonl of benchmarks/arm_benchmark.py")
    ap.add_argument("--problems", nargs="+", help="env/pair problems instead of a log, e.g. 290/6 297/4")
    ap.add_argument("--planner", choices=PLANNERS, help="one OMPL planner on the expert's checks, seeds as "
                    "OMPL's seeds (default: the expert itself, seeds as above)")
    ap.add_argument("--range", type=float, help="the planner's range in rad (with --planner; default: "
                    "the planner's own)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--seeds", default="1-4", help="seeds to try, e.g. 0 or 1-4")
    ap.add_argument("--max-iterations", type=int, default=30_000)
    ap.add_argument("--timeout", type=float, default=600.0, help="wall-clock safety net per try (s)")
    a = ap.parse_args(argv)
    if (a.log is None) == (a.problems is None):
        ap.error("give a benchmark log or --problems, not both or neither")
    if a.range is not None and (a.planner is None or not a.range > 0):
        ap.error(f"--range needs --planner and a value > 0, got {a.range}")
    arm = space_named("panda")
    if a.problems:
        try:
            named = [heldout_problem_named(arm, spec) for spec in a.problems]
        except ValueError as e:
            ap.error(str(e))
        probs = {(p.env_index, p.pair_index): p for p, _ in named}
        failed = list(probs)
    else:
        with open(a.log) as f:
            rows = [json.loads(line) for line in f.read().splitlines()[1:]]
        failed = sorted({(r["env"], r["pair"]) for r in rows if not r["success"]}, key=lambda k: (k[1], k[0]))
        probs = {(p.env_index, p.pair_index): p for p in
                 heldout_problems_for(arm, sorted({e for e, _ in failed}), 10, 0)}
    how = a.planner or "expert"
    try:
        seeds = parse_seeds(a.seeds)
    except ValueError as e:
        ap.error(str(e))
    os.makedirs(a.out, exist_ok=True)
    path = os.path.join(a.out, "arm_unsolved.jsonl")
    done = []
    if os.path.exists(path):
        with open(path) as f:
            for line in f:
                try:
                    done.append(json.loads(line))
                except json.JSONDecodeError:        # a line cut by a kill: tried again
                    pass
    tried = {(r["env"], r["pair"], r["seed"], r["max_iterations"], r.get("planner", "expert"), r.get("range"))
             for r in done}
    solved = {(r["env"], r["pair"]) for r in done if r["success"]}
    expert = ArmExpert(max_iterations=a.max_iterations, timeout=a.timeout)
    with open(path, "a") as log:
        for s in seeds:
            for key in failed:
                if key in solved or (*key, s, a.max_iterations, how, a.range) in tried:
                    continue
                p = probs[key]
                if a.planner:
                    ok, reason, secs, X = one_planner(expert, scene_for(arm, key[0]), p, a.planner, s,
                                                      a.range)
                else:
                    r = expert.plan(scene_for(arm, key[0]), p.start, p.goal,
                                    np.random.default_rng([*key] if s == 0 else [*key, s]))
                    ok, reason, secs, X = bool(r.success), r.reason, r.seconds, r.path
                rec = {"env": key[0], "pair": key[1], "seed": s, "max_iterations": a.max_iterations,
                       "planner": how, "range": a.range,
                       "success": bool(ok), "seconds": round(secs, 1), "reason": reason,
                       "path": None if not ok else np.asarray(X).tolist()}
                log.write(json.dumps(rec) + "\n")
                log.flush()
                done.append(rec)
                if ok:
                    solved.add(key)
                print(f"{key[0]}/{key[1]} {how} seed {s}: {'solved' if ok else reason} {secs:.0f}s",
                      file=sys.stderr, flush=True)
    summary = {f"{e}/{q}": [(r.get("planner", "expert"), r["seed"], r["max_iterations"], r["success"],
                             r["seconds"]) for r in done
                            if (r["env"], r["pair"]) == (e, q)] for e, q in failed}
    print(json.dumps({"failed": len(failed), "solved": sorted(f"{e}/{q}" for e, q in solved),
                      "tries": summary}, indent=1))


if __name__ == "__main__":
    main()

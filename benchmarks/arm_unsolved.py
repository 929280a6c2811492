"""Restarts and larger budgets for the held-out arm problems the expert leaves unsolved.

    python benchmarks/arm_unsolved.py DIR/arm_expert.jsonl --out DIR2 [--seeds 1-4] [--max-iterations 30000]

Reads the failures of ``benchmarks/arm_benchmark.py``'s log and plans each again with the expert
(``ArmExpert``, the benchmark's settings but the budget), seed by seed across the problems: seed 0
is the benchmark's own rng (``default_rng([env, pair])``: with the same budget it repeats the
failure, with a larger one it is what a full run at that budget gives), seed s > 0 a fresh one
(``default_rng([env, pair, s])``). A problem stops at its first solution. Each try is appended to
DIR2/arm_unsolved.jsonl (with its path when solved) and skipped when the command is run again;
prints a summary per problem. Progress on stderr.
"""
import argparse
import json
import os
import sys

import numpy as np

from lit_symplan.benchmark.problems import parse_env_range
from lit_symplan.benchmark.streams import heldout_problems_for, scene_for
from lit_symplan.geometry.spaces import space_named
from lit_symplan.planners.arm_expert import ArmExpert


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log", help="arm_expert.jsonl of benchmarks/arm_benchmark.py")
    ap.add_argument("--out", required=True)
    ap.add_argument("--seeds", default="1-4", help="seeds to try, e.g. 0 or 1-4")
    ap.add_argument("--max-iterations", type=int, default=30_000)
    ap.add_argument("--timeout", type=float, default=600.0, help="wall-clock safety net per try (s)")
    a = ap.parse_args(argv)
    with open(a.log) as f:
        rows = [json.loads(line) for line in f.read().splitlines()[1:]]
    failed = sorted({(r["env"], r["pair"]) for r in rows if not r["success"]}, key=lambda k: (k[1], k[0]))
    arm = space_named("panda")
    probs = {(p.env_index, p.pair_index): p for p in
             heldout_problems_for(arm, sorted({e for e, _ in failed}), 10, 0)}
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
    tried = {(r["env"], r["pair"], r["seed"], r["max_iterations"]) for r in done}
    solved = {(r["env"], r["pair"]) for r in done if r["success"]}
    expert = ArmExpert(max_iterations=a.max_iterations, timeout=a.timeout)
    with open(path, "a") as log:
        for s in parse_env_range(a.seeds):
            for key in failed:
                if key in solved or (*key, s, a.max_iterations) in tried:
                    continue
                p = probs[key]
                rng = np.random.default_rng([*key] if s == 0 else [*key, s])
                r = expert.plan(scene_for(arm, key[0]), p.start, p.goal, rng)
                rec = {"env": key[0], "pair": key[1], "seed": s, "max_iterations": a.max_iterations,
                       "success": bool(r.success), "seconds": round(r.seconds, 1), "reason": r.reason,
                       "path": None if not r.success else np.asarray(r.path).tolist()}
                log.write(json.dumps(rec) + "\n")
                log.flush()
                done.append(rec)
                if r.success:
                    solved.add(key)
                print(f"{key[0]}/{key[1]} seed {s}: {'solved' if r.success else r.reason} {r.seconds:.0f}s",
                      file=sys.stderr, flush=True)
    summary = {f"{e}/{q}": [(r["seed"], r["max_iterations"], r["success"], r["seconds"]) for r in done
                            if (r["env"], r["pair"]) == (e, q)] for e, q in failed}
    print(json.dumps({"failed": len(failed), "solved": sorted(f"{e}/{q}" for e, q in solved),
                      "tries": summary}, indent=1))


if __name__ == "__main__":
    main()

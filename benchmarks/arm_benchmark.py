"""The Panda's classical rows on the held-out tabletop problems: straight interpolation and the expert.

    python benchmarks/arm_benchmark.py --out DIR [--envs 250-299] [--max-iterations 30000] \
        [--attempts 1] [--escalation default|none]

The expert visits the problems pair by pair across the environments (pair 0 of every
environment, then pair 1, ...), so a run stopped early has measured an even sample; each result
is appended to DIR/arm_expert.jsonl as it comes (with its path), and rerunning the same command
resumes: the problems already in that file are not planned again (each problem has its own seeded
rng, so a resumed run ends as an uninterrupted one, the expert's wall-clock safety net aside; the
file's first line names the problems hash and the budget, and a different one is refused). The
expert's restart policy (``--attempts`` RRT-Connect solves, then ``--escalation``: ``default`` is
``arm_expert.ESCALATION``, ``none`` stops after the attempts) may grow on a rerun: a log written with a
policy whose steps begin the new one's keeps its solved problems (the steps that solved them are
the same, with the same seeds) and plans its failures again. At the
end it writes DIR/arm_benchmark.json
(summary) and DIR/arm_expert_paths.npz (the expert's paths, for ``benchmarks/arm_judge.py``)
and prints the summary. Progress on stderr.
"""
import argparse
import json
import os
import sys
import time

import numpy as np

from lit_symplan.benchmark.problems import parse_env_range, problems_hash
from lit_symplan.benchmark.streams import heldout_problems_for, scene_for
from lit_symplan.constants import N_WAYPOINTS
from lit_symplan.geometry.spaces import space_named
from lit_symplan.planners.arm_expert import ESCALATION
from lit_symplan.planners.experts import expert_for


def policy(head: dict) -> list:
    """A log header's restart policy as its steps (an old header without one: one attempt)."""
    steps = [["RRTConnect", head["max_iterations"]]] * head.get("attempts", 1)
    return steps + [list(e) for e in head.get("escalation", [])]


def compatible(old: dict, new: dict) -> bool:
    """Whether a log of header ``old`` may be resumed under ``new``: the same problems, budget and
    safety net, and old's restart steps the beginning of new's (so its solved problems stay solved
    identically; its failures are planned again)."""
    same = all(old.get(k) == new[k] for k in ("problems_hash", "max_iterations", "timeout"))
    a, b = policy(old), policy(new)
    return same and len(a) <= len(b) and b[:len(a)] == a


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--envs", default="250-299")
    ap.add_argument("--pairs", type=int, default=10)
    ap.add_argument("--max-iterations", type=int, default=30_000)
    ap.add_argument("--timeout", type=float, default=600.0, help="wall-clock safety net per solve (s)")
    ap.add_argument("--attempts", type=int, default=1, help="RRT-Connect solves from fresh trees")
    ap.add_argument("--escalation", choices=("default", "none"), default="default",
                    help="the planners tried after the attempts fail (default: arm_expert.ESCALATION)")
    a = ap.parse_args(argv)
    escalation = ESCALATION if a.escalation == "default" else ()
    arm = space_named("panda")
    envs = parse_env_range(a.envs)
    probs = heldout_problems_for(arm, envs, a.pairs, 0)
    scenes = {e: scene_for(arm, e) for e in envs}
    S = np.stack([p.start for p in probs])
    G = np.stack([p.goal for p in probs])
    tau = np.linspace(0, 1, N_WAYPOINTS)[None, :, None]
    from lit_symplan.geometry.scene import Scene
    stacked = Scene.stack([scenes[e] for e in envs])
    env = np.array([envs.index(p.env_index) for p in probs])
    straight = arm.clearance(S[:, None] + tau * (G - S)[:, None], env, stacked) >= 0
    print(f"straight free {straight.mean():.4f} of {len(probs)}", file=sys.stderr, flush=True)
    os.makedirs(a.out, exist_ok=True)
    head = {"problems_hash": problems_hash(probs), "max_iterations": a.max_iterations, "timeout": a.timeout,
            "attempts": a.attempts, "escalation": [list(e) for e in escalation]}
    done = {}
    log_path = os.path.join(a.out, "arm_expert.jsonl")
    if os.path.exists(log_path):
        with open(log_path) as f:
            lines = f.read().splitlines()
        old = json.loads(lines[0]) if lines else {}
        if not compatible(old, head):
            raise SystemExit(f"error: {log_path} is of another run (its first line {old} is neither {head} "
                             f"nor the same run with fewer restart steps)")
        grown = policy(old) != policy(head)
        for line in lines[1:]:
            try:
                r = json.loads(line)
            except json.JSONDecodeError:          # a line cut by a kill: planned again
                continue
            if r["success"] or not grown:         # a failure under fewer steps is planned again
                done[(r["env"], r["pair"])] = r
        print(f"resuming: {len(done)} of {len(probs)} done", file=sys.stderr, flush=True)
    with open(log_path + ".tmp", "w") as f:      # rewritten whole (drops a cut last line), then appended
        f.write(json.dumps(head) + "\n")
        for r in done.values():
            f.write(json.dumps(r) + "\n")
    os.replace(log_path + ".tmp", log_path)
    log = open(log_path, "a")
    expert = expert_for(arm, max_iterations=a.max_iterations, timeout=a.timeout, attempts=a.attempts,
                        escalation=escalation)
    ok, secs, reasons, by, paths = [], [], [], [], np.full((len(probs), N_WAYPOINTS, 7), np.nan)
    order = sorted(range(len(probs)), key=lambda i: (probs[i].pair_index, probs[i].env_index))
    for n, i in enumerate(order):
        p = probs[i]
        r = done.get((p.env_index, p.pair_index))
        if r is None:
            rng = np.random.default_rng([p.env_index, p.pair_index])
            res = expert.plan(scenes[p.env_index], p.start, p.goal, rng)
            r = {"env": p.env_index, "pair": p.pair_index, "success": bool(res.success),
                 "seconds": round(res.seconds, 3), "reason": res.reason,
                 "attempts": res.info.get("attempts"), "planner": res.info.get("planner", "RRTConnect"),
                 "path": None if res.path is None else np.asarray(res.path).tolist()}
            log.write(json.dumps(r) + "\n")
            log.flush()
        ok.append(bool(r["success"]))
        if r["success"]:
            by.append(r.get("planner", "RRTConnect"))
        secs.append(r["seconds"])
        if r["path"] is not None:
            paths[i] = np.asarray(r["path"])
        if not r["success"]:
            reasons.append(f"env {p.env_index} pair {p.pair_index}: {r['reason']}")
        print(f"{n + 1}/{len(probs)} ok={np.mean(ok):.3f} {r['seconds']:.1f}s", file=sys.stderr, flush=True)
    ok = np.array(ok)[np.argsort(order)]
    secs = np.array(secs)[np.argsort(order)]
    recheck = arm.clearance(np.nan_to_num(paths), env, stacked) >= 0
    out = {"problems": len(probs), "problems_hash": problems_hash(probs),
           "straight_free": float(straight.mean()), "expert_success": float(ok.mean()),
           "expert_rechecked_free": float((recheck & ok).mean()),
           "expert_seconds_median": float(np.median(secs)), "expert_seconds_max": float(np.max(secs)),
           "max_iterations": a.max_iterations, "attempts": a.attempts, "escalation": head["escalation"],
           "solved_by": {k: int(v) for k, v in zip(*np.unique(by, return_counts=True))}, "failures": reasons}
    np.savez(os.path.join(a.out, "arm_expert_paths.npz"), paths=paths, success=ok, env_index=np.array(
        [p.env_index for p in probs]), pair_index=np.array([p.pair_index for p in probs]))
    with open(os.path.join(a.out, "arm_benchmark.json"), "w") as f:
        json.dump(out, f, indent=1)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    t0 = time.perf_counter()
    main()
    print(f"{time.perf_counter() - t0:.0f} s", file=sys.stderr)

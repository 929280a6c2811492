"""Our arm collision verdicts against pybullet's on the URDF's collision meshes.

    python benchmarks/arm_judge.py --out DIR [--random 500] [--configs 2000] \
        [--expert DIR/arm_expert_paths.npz]

Paths: ``--random`` straight joint-space paths (64 waypoints) in the held-out tabletop scenes,
from a held-out start to a random perturbation of it (normal, 0.5 rad per joint, clipped to
the limits), so that about half pass our check; and, given ``--expert``, the expert's paths.
For every path: our dense check, and the judge (``PandaMeshJudge.path_collides``, twice as
dense). Prints and writes DIR/arm_judge.json: how many we call free, how many of those collide
for the judge (the target is none), and the conservative rate (the judge finds free among those
we call colliding). Configurations: ``--configs`` uniform in the joint limits, once with no clutter
(self-contact only: ``PandaMeshJudge.self_contact``) and once in the held-out scenes (the judge's
full verdict), and the 1,000 ends of the held-out problems: how many we call free that the judge
calls in contact (the target is none), and how many of the judge's free ones we reject (with no
clutter: by the link 5 / wrist table, by the sphere pairs, or both). First, link 5 against the
wrist alone at 20,000 random configurations: the judge against the table's bound.
Progress on stderr.
"""
import argparse
import json
import os
import sys

import numpy as np

from lit_symplan.benchmark.streams import heldout_problems_for, scene_for
from lit_symplan.constants import N_WAYPOINTS
from lit_symplan.geometry.arm_collision import arm_clearance
from lit_symplan.geometry.mesh_judge import PandaMeshJudge
from lit_symplan.geometry.panda import panda
from lit_symplan.geometry.spaces import space_named


def judge(paths, envs, arm):
    ours, theirs = np.zeros(len(paths), bool), np.zeros(len(paths), bool)
    done = 0
    for e in sorted(set(int(v) for v in envs)):          # one judge per scene
        scene = scene_for(arm, e)
        with PandaMeshJudge(scene) as J:
            for i in [i for i, v in enumerate(envs) if int(v) == e]:
                ours[i] = arm_clearance(paths[i], scene) >= 0
                theirs[i] = not J.path_collides(paths[i])
                done += 1
        print(f"{done}/{len(paths)}", file=sys.stderr, flush=True)
    return {"paths": len(ours), "we_call_free": int(ours.sum()), "judge_free": int(theirs.sum()),
            "we_free_judge_collides": int((ours & ~theirs).sum()),
            "we_collide_judge_free": int((~ours & theirs).sum()),
            "conservative_rate": float((~ours & theirs).sum() / max(1, (~ours).sum()))}


def perturbation_paths(probs, n, seed=7):
    """n straight joint-space paths (64 waypoints), each from a held-out start (the problems in turn)
    to a random perturbation of it (normal, 0.5 rad per joint, clipped to the limits) -> (paths, envs)."""
    m = panda()
    rng = np.random.default_rng(seed)
    tau = np.linspace(0, 1, N_WAYPOINTS)[:, None]
    paths, envs = [], []
    for i in range(n):
        p = probs[i % len(probs)]
        b = np.clip(p.start + rng.normal(scale=0.5, size=7), m.lower, m.upper)
        paths.append(p.start + tau * (b - p.start))
        envs.append(p.env_index)
    return paths, envs


def configurations(n, arm, probs):
    """Random configurations (no clutter; held-out scenes) and the problems' ends against the judge."""
    from lit_symplan.geometry.arm_collision import configuration_clearance
    m = panda()
    q = np.random.default_rng(8).uniform(m.lower, m.upper, size=(n, 7))
    empty = _empty()
    ours = configuration_clearance(q, empty) >= 0
    with PandaMeshJudge(empty) as J:
        depth = np.array([J.self_contact(x) for x in q])
    free = depth >= 0
    wrist, spheres = wrist_terms(q)
    rejected, w, sp = ~ours & free, wrist < 0, spheres < 0
    out = {"no_clutter": {"configs": n, "we_call_free": int(ours.sum()), "judge_free": int(free.sum()),
                          "we_free_judge_contact": int((ours & ~free).sum()),
                          "judge_free_we_reject": float(rejected.sum() / max(1, free.sum())),
                          "rejected_by_wrist_table_only": int(np.sum(rejected & w & ~sp)),
                          "rejected_by_sphere_pairs_only": int(np.sum(rejected & ~w & sp)),
                          "rejected_by_both": int(np.sum(rejected & w & sp))}}
    envs = 250 + np.arange(n) % 50
    ours, theirs = np.zeros(n, bool), np.zeros(n, bool)
    for e in range(250, 300):
        scene = scene_for(arm, e)
        idx = np.flatnonzero(envs == e)
        ours[idx] = configuration_clearance(q[idx], scene) >= 0
        with PandaMeshJudge(scene) as J:
            theirs[idx] = [not J.collides(x) for x in q[idx]]
    out["scenes"] = {"configs": n, "we_call_free": int(ours.sum()), "judge_free": int(theirs.sum()),
                     "we_free_judge_collides": int((ours & ~theirs).sum()),
                     "judge_free_we_reject": float((~ours & theirs).sum() / max(1, theirs.sum()))}
    bad_self, bad_any = 0, 0
    for e in range(250, 300):
        with PandaMeshJudge(scene_for(arm, e)) as J:
            for p in [p for p in probs if p.env_index == e]:
                for x in (p.start, p.goal):
                    bad_self += J.self_contact(x) < 0
                    bad_any += J.collides(x)
    out["heldout_ends"] = {"ends": 2 * len(probs), "judge_self_contact": int(bad_self),
                           "judge_collides": int(bad_any)}
    print(json.dumps(out), file=sys.stderr, flush=True)
    return out


def wrist_terms(q):
    """Configurations (n, 7) -> (the wrist table's term (n,), the sphere pairs' least clearance (n,))
    with no clutter: the two parts of our self-check."""
    from lit_symplan.geometry.arm_collision import arm_arrays, paths_clearance
    from lit_symplan.geometry.compiled import batched_scene_arrays
    from lit_symplan.geometry.wrist_table import wrist_table, wrist_term
    W = wrist_table()
    robot = list(arm_arrays())
    robot[11] = np.zeros((0, 0))                                  # the sphere pairs alone
    P = np.ascontiguousarray(q[:, None], np.float64)
    spheres = paths_clearance(P, np.zeros(len(q), np.int64), 0.01, *robot, *batched_scene_arrays(_empty()))
    return np.array([wrist_term(x, W.table, W.params) for x in q]), spheres


def _empty():
    from lit_symplan.geometry.scene import Scene
    return Scene(np.full((1, 3), 50.0), np.array([0.1]), np.zeros((0, 3)), np.zeros((0, 3)),
                 np.zeros((0, 3, 3)))


def pair_samples(n=20000):
    """Link 5 against the wrist at n random configurations (q6, q7 off the table's grid): the
    judge's distance over its pairs of the two (``wrist_table.judge_pairs``) against the table's
    lower bound: where each calls contact, and the bound above the judge (the target is never)."""
    from lit_symplan.geometry.wrist_table import judge_distance, judge_pairs, wrist_table, wrist_term
    m, W = panda(), wrist_table()
    q = np.random.default_rng(9).uniform(m.lower, m.upper, size=(n, 7))
    bound = np.array([wrist_term(x, W.table, W.params) for x in q])
    with PandaMeshJudge(_empty()) as J:
        pairs = judge_pairs(J)
        d = np.array([judge_distance(J, pairs, x) for x in q])
        names = [(J.link_name[a], J.link_name[b]) for a, b in pairs]
    return {"samples": n, "judge_pairs": names, "judge_touch": float(np.mean(d < 0)),
            "table_touch": float(np.mean(bound < 0)),
            "judge_touch_table_free": int(np.sum((d < 0) & (bound >= 0))),
            "judge_free_table_rejects": float(np.sum((d >= 0) & (bound < 0)) / max(1, np.sum(d >= 0))),
            "bound_minus_judge_max": float(np.max(bound - d)),
            "judge_minus_bound_mean": float(np.mean(d - bound))}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--random", type=int, default=500)
    ap.add_argument("--expert", default=None)
    ap.add_argument("--configs", type=int, default=0, help="random configurations (and the problems' ends)")
    a = ap.parse_args(argv)
    arm = space_named("panda")
    probs = heldout_problems_for(arm, range(250, 300), 10, 0)
    paths, envs = perturbation_paths(probs, a.random)
    out = {"link5_wrist": pair_samples()}
    print(json.dumps(out), file=sys.stderr, flush=True)
    if a.configs:
        out["configurations"] = configurations(a.configs, arm, probs)
    out["random"] = judge(paths, envs, arm)
    if a.expert:
        d = np.load(a.expert)
        ok = d["success"]
        out["expert"] = judge(d["paths"][ok], d["env_index"][ok], arm)
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "arm_judge.json"), "w") as f:
        json.dump(out, f, indent=1)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()

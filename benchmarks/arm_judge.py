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
calls in contact (the target is none), and how many of the judge's free ones we reject.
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


def configurations(n, arm, probs):
    """Random configurations (no clutter; held-out scenes) and the problems' ends against the judge."""
    from lit_symplan.geometry.arm_collision import configuration_clearance
    from lit_symplan.geometry.scene import Scene
    m = panda()
    q = np.random.default_rng(8).uniform(m.lower, m.upper, size=(n, 7))
    empty = Scene(np.full((1, 3), 50.0), np.array([0.1]), np.zeros((0, 3)), np.zeros((0, 3)),
                  np.zeros((0, 3, 3)))
    ours = configuration_clearance(q, empty) >= 0
    with PandaMeshJudge(empty) as J:
        depth = np.array([J.self_contact(x) for x in q])
    free = depth >= 0
    out = {"no_clutter": {"configs": n, "we_call_free": int(ours.sum()), "judge_free": int(free.sum()),
                          "we_free_judge_contact": int((ours & ~free).sum()),
                          "judge_free_we_reject": float((~ours & free).sum() / max(1, free.sum()))}}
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


def pair_grid(n6=150, n7=120):
    """Link 5 against the wrist on a (q6, q7) grid of the limits (the pair's relative pose depends
    on nothing else): where the judge's meshes touch, where the pair-only spheres do."""
    from lit_symplan.geometry.panda_spheres import panda_spheres
    from lit_symplan.geometry.scene import Scene
    m, S = panda(), panda_spheres()
    Q = np.zeros((n6, n7, 7))
    Q[..., 5] = np.linspace(m.lower[5], m.upper[5], n6)[:, None]
    Q[..., 6] = np.linspace(m.lower[6], m.upper[6], n7)[None]
    Q[..., 3] = -1.5
    Q = Q.reshape(-1, 7)
    T = m.fk(Q)[:, S.frame]
    c = np.einsum("bsij,sj->bsi", T[..., :3, :3], S.centre) + T[..., :3, 3]
    pairs = S.self_pairs[S.pair_only[S.self_pairs].any(axis=1)]
    a, b = pairs[:, 0], pairs[:, 1]
    ours = (np.linalg.norm(c[:, a] - c[:, b], axis=-1) - S.radius[a] - S.radius[b]).min(axis=1) < 0
    empty = Scene(np.full((1, 3), 50.0), np.array([0.1]), np.zeros((0, 3)), np.zeros((0, 3)),
                  np.zeros((0, 3, 3)))
    with PandaMeshJudge(empty) as J:
        link5 = J.joints[4]
        J.self_pairs = [(x, y) for x, y in J.self_pairs if link5 in (x, y) and max(x, y) > J.joints[6] - 1]
        touch = np.array([J.self_contact(q) < 0 for q in Q])
    return {"grid": [n6, n7], "judge_pairs": J.self_pairs, "judge_touch": float(touch.mean()),
            "spheres_touch": float(ours.mean()), "judge_touch_spheres_free": int((touch & ~ours).sum())}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--random", type=int, default=500)
    ap.add_argument("--expert", default=None)
    ap.add_argument("--configs", type=int, default=0, help="random configurations (and the problems' ends)")
    a = ap.parse_args(argv)
    arm, m = space_named("panda"), panda()
    probs = heldout_problems_for(arm, range(250, 300), 10, 0)
    rng = np.random.default_rng(7)
    tau = np.linspace(0, 1, N_WAYPOINTS)[:, None]
    paths, envs = [], []
    for i in range(a.random):
        p = probs[i % len(probs)]
        b = np.clip(p.start + rng.normal(scale=0.5, size=7), m.lower, m.upper)
        paths.append(p.start + tau * (b - p.start))
        envs.append(p.env_index)
    out = {"link5_wrist_grid": pair_grid()}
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

"""The Panda's sphere cover at several sphere counts: what it rejects against the mesh judge, and
what its kernels cost.

    python benchmarks/arm_cover.py --out DIR [--configs 2000] [--scales 1 1.5 2] [--paths 48] \
        [--rounds 5] [--baseline COVER.npz]
    python benchmarks/arm_cover.py --save COVER.npz      # the package's cover, for --baseline

Covers: the package's fit (``panda_spheres``) with every link's ``SPHERES_PER_LINK`` scaled (rounded,
at least the package's; the fixed base kept). Each is swapped in for the package's check
(``configuration_clearance``, ``arm_clearance``, ``arm_collision_cost``) through the cover arrays
those read, so its verdicts are the package's with that cover. ``--baseline`` adds a cover saved by ``--save``
(e.g. under another checkout's PYTHONPATH), whose row the ratios are taken against.

Judge: ``--configs`` uniform configurations (seed 8, 40 a scene of envs 250..299, as
``arm_judge.py --configs``), judged once by pybullet (``PandaMeshJudge``: the full verdict in the
scene, self contact with no clutter, and every link's mesh distance to its nearest obstacle up to
0.1 m). For each cover: how many of the judge's free configurations it rejects (in the scenes; with
no clutter), how many it calls free that the judge does not, per-link false free (a link's spheres
clear every obstacle while its mesh touches one), and on the rejected judge-free configurations,
whose spheres touch an obstacle first and how far that link's mesh still is (the gap).

Cost: the dense check (``arm_clearance``) of ``--paths`` straight paths (64 waypoints, held-out
start to a 0.5 rad perturbation, as ``arm_judge.py --random``) and the cost kernel
(``arm_collision_cost``, hinge at 0.02 m, self pairs at 0.01 m) at their waypoints; each round
calls every cover once in turn (interleaved), and the least CPU time (``time.process_time``: on a
shared machine wall time mostly measures the neighbours; run with NUMBA_NUM_THREADS=1) of
``--rounds`` is kept. Writes
DIR/arm_cover.json and prints a markdown table; progress on stderr.
"""
import argparse
import json
import os
import sys
import time
from types import SimpleNamespace

import numpy as np

import lit_symplan.geometry.arm_collision as arm_collision
import lit_symplan.geometry.arm_jacobian as arm_jacobian
import lit_symplan.geometry.panda_spheres as ps
from lit_symplan.benchmark.streams import heldout_problems_for, scene_for
from lit_symplan.geometry.compiled import batched_scene_arrays, scene_arrays, sdf_points
from lit_symplan.geometry.mesh_judge import PandaMeshJudge
from lit_symplan.geometry.panda import panda
from lit_symplan.geometry.point_costs import HINGE
from lit_symplan.geometry.scene import Scene
from lit_symplan.geometry.spaces import space_named

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from arm_judge import perturbation_paths  # noqa: E402  (the judge's straight perturbation paths)

_ARRAYS, _GROUPS = arm_collision.arm_arrays, arm_collision.arm_groups     # the package's cached builders
_CAP = 0.1          # m: mesh distances beyond this are not needed (a gap is below it)


def empty_scene() -> Scene:
    """No clutter: one scene sphere 50 m away."""
    return Scene(np.full((1, 3), 50.0), np.array([0.1]), np.zeros((0, 3)), np.zeros((0, 3)),
                 np.zeros((0, 3, 3)))


def cover_arrays(S):
    """A cover (``PandaSpheres`` or its fields) -> (S, kernel arrays, groups), built by the
    package's own builders (``arm_arrays``, ``arm_groups``) reading S instead of the fitted cover."""
    keep = arm_collision.panda_spheres
    arm_collision.panda_spheres = lambda: S
    try:
        return S, _ARRAYS.__wrapped__(), _GROUPS.__wrapped__()
    finally:
        arm_collision.panda_spheres = keep


def fit_cover(scale: float):
    """The package's fit with the per-link counts scaled (rounded, at least the package's; the
    fixed base kept)."""
    base = dict(ps.SPHERES_PER_LINK)
    try:
        ps.SPHERES_PER_LINK = {k: v if k == "panda_link0" else max(v, round(v * scale))
                               for k, v in base.items()}
        return cover_arrays(ps.panda_spheres.__wrapped__())
    finally:
        ps.SPHERES_PER_LINK = base


_FIELDS = ("frame", "centre", "radius", "body", "moving", "self_pairs", "reach")


def load_cover(path: str):
    d = np.load(path)
    missing = [f for f in _FIELDS if f not in d]
    if missing:
        raise SystemExit(f"{path} lacks the cover fields {missing}")
    return cover_arrays(SimpleNamespace(**{f: np.ascontiguousarray(d[f]) for f in _FIELDS}))


def use(cover) -> None:
    """Point the package's kernels' front ends at one cover's arrays."""
    _, arrays, groups = cover
    for mod in (arm_collision, arm_jacobian):
        mod.arm_arrays, mod.arm_groups = (lambda: arrays), (lambda: groups)


def judge_configs(q, envs, arm):
    """pybullet once: scene verdict (N,), no-clutter self contact (N,), per-link mesh distance
    {link name: (N,)} to the nearest obstacle (capped at _CAP)."""
    p_names = {}
    with PandaMeshJudge(empty_scene()) as J:
        self_free = np.array([J.self_contact(x) >= 0 for x in q])
        for j in range(J.p.getNumJoints(J.robot, physicsClientId=J.cid)):
            p_names[j] = J.p.getJointInfo(J.robot, j, physicsClientId=J.cid)[12].decode()
    free = np.zeros(len(q), bool)
    dist = {n: np.full(len(q), _CAP) for n in p_names.values()}
    for e in sorted(set(envs.tolist())):
        with PandaMeshJudge(scene_for(arm, e)) as J:
            for i in np.flatnonzero(envs == e):
                free[i] = not J.collides(q[i])              # sets q[i]
                for ob in J.obstacles:
                    for c in J.p.getClosestPoints(J.robot, ob, _CAP, physicsClientId=J.cid):
                        if c[3] >= 0:
                            n = p_names[c[3]]
                            dist[n][i] = min(dist[n][i], c[8])
        print(f"judged env {e}", file=sys.stderr, flush=True)
    return free, self_free, dist


def link_clearance(S, q, envs, arm):
    """-> (links, (N, L)): the smallest sdf(c_s) - r_s over each moving link's spheres."""
    m = panda()
    mv = np.flatnonzero(S.moving)
    T = m.fk(q)[:, S.frame[mv]]                                            # (N, S, 4, 4)
    W = np.einsum("nsij,sj->nsi", T[..., :3, :3], S.centre[mv]) + T[..., :3, 3]
    clr = np.empty((len(q), len(mv)))
    for e in sorted(set(envs.tolist())):
        i = np.flatnonzero(envs == e)
        a = scene_arrays(scene_for(arm, e))
        clr[i] = sdf_points(np.ascontiguousarray(W[i].reshape(-1, 3)), *a[:5]).reshape(len(i), -1)
    clr -= S.radius[mv]
    names = [m.frame_names[f] for f in S.frame[mv]]
    links = list(dict.fromkeys(names))
    return links, np.stack([clr[:, [k for k, n in enumerate(names) if n == L]].min(1) for L in links], 1)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--configs", type=int, default=2000)
    ap.add_argument("--scales", type=float, nargs="+", default=[1.0, 1.5, 2.0])
    ap.add_argument("--paths", type=int, default=48)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--baseline", default=None, help="a cover written by --save (the first row)")
    ap.add_argument("--save", default=None, help="write the package's cover to this .npz and stop")
    a = ap.parse_args(argv)
    if a.save:
        S = ps.panda_spheres()
        np.savez(a.save, **{f: getattr(S, f) for f in _FIELDS})
        return
    if a.configs < 0 or a.paths < 1 or a.rounds < 1 or min(a.scales) < 1:
        raise SystemExit("--configs must be >= 0, --paths, --rounds positive and every scale >= 1")
    arm, m = space_named("panda"), panda()
    q = np.random.default_rng(8).uniform(m.lower, m.upper, size=(a.configs, 7))
    envs = 250 + np.arange(a.configs) % 50
    covers = ([load_cover(a.baseline)] if a.baseline else []) + [fit_cover(s) for s in a.scales]
    labels = (["baseline"] if a.baseline else []) + [f"x{s:g}" for s in a.scales]
    print("fitted", file=sys.stderr, flush=True)
    free, self_free, dist = judge_configs(q, envs, arm) if a.configs else (None, None, None)

    rows = []
    for lab, cover in zip(labels, covers):
        S = cover[0]
        rows.append({"cover": lab, "spheres": int(S.moving.sum()), "self_pairs": int(len(S.self_pairs))})
        if not a.configs:
            continue
        use(cover)
        ours = np.zeros(len(q), bool)
        for e in sorted(set(envs.tolist())):
            i = np.flatnonzero(envs == e)
            ours[i] = arm_collision.configuration_clearance(q[i], scene_for(arm, e)) >= 0
        ours_self = arm_collision.configuration_clearance(q, empty_scene()) >= 0
        links, lc = link_clearance(S, q, envs, arm)
        mesh = np.stack([dist[L] for L in links], 1)
        rejected = free & ~ours & (lc < 0).any(1)              # judge-free, an obstacle touches a sphere
        first = np.argmin(lc, axis=1)
        by_link = {}
        for k, L in enumerate(links):
            g = mesh[rejected & (first == k), k]
            if len(g):
                by_link[L] = {"first": int(len(g)), "gap_mm_median": round(1e3 * float(np.median(g)), 1),
                              "gap_mm_min": round(1e3 * float(g.min()), 1)}
        rows[-1].update({"scene_judge_free": int(free.sum()), "scene_we_free": int(ours.sum()),
                     "scene_false_free": int((ours & ~free).sum()),
                     "scene_reject": float((~ours & free).sum() / max(1, free.sum())),
                     "noclutter_judge_free": int(self_free.sum()), "noclutter_we_free": int(ours_self.sum()),
                     "noclutter_false_free": int((ours_self & ~self_free).sum()),
                     "noclutter_reject": float((~ours_self & self_free).sum() / max(1, self_free.sum())),
                     "link_false_free": int(((lc >= 0) & (mesh < 0)).sum()), "first_touch": by_link})
        print(json.dumps(rows[-1]), file=sys.stderr, flush=True)

    probs = heldout_problems_for(arm, range(250, 300), 10, 0)
    paths, penv = perturbation_paths(probs, a.paths)        # arm_judge's paths, the same seed
    penv = [e - 250 for e in penv]
    paths, penv = np.stack(paths), np.array(penv)
    scenes = Scene.stack([scene_for(arm, e) for e in range(250, 300)])
    rows_arrays = tuple(x[penv] for x in batched_scene_arrays(scenes))   # one scene row a path
    calls = {"dense": lambda: arm_collision.arm_clearance_multi(paths, penv, scenes),
             "cost": lambda: arm_jacobian.arm_collision_cost(paths, rows_arrays, HINGE, 0.02, 0.01)}
    best = {(k, i): np.inf for k in calls for i in range(len(covers))}
    for r in range(a.rounds + 1):                          # round 0: numba's compile / cache load
        for i, cover in enumerate(covers):
            use(cover)
            for k, f in calls.items():
                t = time.process_time()
                f()
                if r:
                    best[k, i] = min(best[k, i], time.process_time() - t)
    for i, row in enumerate(rows):
        row.update({f"{k}_ms": 1e3 * best[k, i] for k in calls})
        row.update({f"{k}_ratio": best[k, i] / best[k, 0] for k in calls})
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "arm_cover.json"), "w") as f:
        json.dump(rows, f, indent=1)
    print("| cover | spheres (self pairs) | in-scene rejection | no-clutter rejection "
          "| false free (scene / no clutter / per link) | dense check ms (x) | cost kernel ms (x) |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        judged = "- | - | -"
        if a.configs:
            judged = (f"{100 * r['scene_reject']:.1f}% | {100 * r['noclutter_reject']:.1f}% "
                      f"| {r['scene_false_free']} / {r['noclutter_false_free']} / {r['link_false_free']}")
        print(f"| {r['cover']} | {r['spheres']} ({r['self_pairs']}) | {judged} | {r['dense_ms']:.0f} "
              f"({r['dense_ratio']:.2f}) | {r['cost_ms']:.1f} ({r['cost_ratio']:.2f}) |")


if __name__ == "__main__":
    main()

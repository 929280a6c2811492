"""CPU time of the arm's dense check (``arm_collision.arm_clearance``) and of its continuous edge
check (``segment_free``) on fixed paths, for comparing two checkouts of the package.

    python benchmarks/arm_dense_cost.py [--paths 200] [--repeats 5]

Paths: straight joint-space paths (64 waypoints) in the held-out tabletop scenes 250..299, from a
held-out start to a random perturbation of it (normal, 0.5 rad per joint, clipped), as in
``arm_judge.py --random``; edges: the same start-to-end segments, checked continuously. Prints one
JSON line: the best of ``repeats`` wall times (ms, after a warm-up call), the free counts and a
digest of the values (two checkouts with the same check give the same digest). Run it alternately
under each checkout's PYTHONPATH, one process at a time, for a ratio measured in one sitting.
"""
import argparse
import hashlib
import json
import time

import numpy as np

from lit_symplan.benchmark.streams import heldout_problems_for, scene_for
from lit_symplan.constants import N_WAYPOINTS
from lit_symplan.geometry.arm_collision import arm_arrays, arm_clearance, segment_free
from lit_symplan.geometry.compiled import scene_arrays
from lit_symplan.geometry.panda import panda
from lit_symplan.geometry.spaces import space_named


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--paths", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args(argv)
    arm, m = space_named("panda"), panda()
    probs = heldout_problems_for(arm, range(250, 300), 10, 0)
    rng = np.random.default_rng(7)
    tau = np.linspace(0, 1, N_WAYPOINTS)[:, None]
    work = {}
    for i in range(a.paths):
        p = probs[i % len(probs)]
        b = np.clip(p.start + rng.normal(scale=0.5, size=7), m.lower, m.upper)
        work.setdefault(p.env_index, []).append(p.start + tau * (b - p.start))
    scenes = {e: scene_for(arm, e) for e in work}
    tails = {e: scene_arrays(s) + (int(scene_arrays(s)[1].shape[0]), int(scene_arrays(s)[3].shape[0]))
             for e, s in scenes.items()}
    robot = arm_arrays()

    def dense():
        return np.concatenate([arm_clearance(np.stack(P), scenes[e]) for e, P in work.items()])

    def edges():
        return np.array([segment_free(P[0], P[-1], 0.0, 1e-3, *robot, *tails[e]) for e, Ps in work.items()
                         for P in Ps])
    out = {}
    for name, f in (("dense", dense), ("segment_free", edges)):
        v = f()                                                          # warm-up (numba's cache)
        best = np.inf
        for _ in range(a.repeats):
            t = time.perf_counter()
            f()
            best = min(best, time.perf_counter() - t)
        out[name] = {"ms": 1e3 * best, "free": int(np.sum(v >= 0) if name == "dense" else np.sum(v)),
                     "digest": hashlib.sha256(np.asarray(v, np.float64).tobytes()).hexdigest()[:12]}
    print(json.dumps(out))


if __name__ == "__main__":
    main()

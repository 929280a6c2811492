"""Straight joint-space interpolation on the Panda's held-out tabletop problems.

    python benchmarks/arm_calibration.py [--spheres 6 --boxes 6 --size-scale 1.0] [--envs 250-299]

Prints JSON: the fraction of problems whose straight joint-space segment (64 waypoints) passes
the dense check, for the clutter asked for (defaults: the calibrated benchmark).
"""
import argparse
import json
import time

import numpy as np

from lit_symplan.benchmark.arm_problems import arm_heldout_problems
from lit_symplan.benchmark.problems import parse_env_range
from lit_symplan.benchmark.tabletop import ARM_BOXES, ARM_SPHERES, make_tabletop_scenes
from lit_symplan.constants import N_WAYPOINTS
from lit_symplan.geometry.arm_collision import arm_clearance_multi


def straight_free(envs, n_spheres, n_boxes, size_scale, pairs=10):
    kw = dict(n_spheres=n_spheres, n_boxes=n_boxes, size_scale=size_scale)
    probs = arm_heldout_problems(envs, pairs, **kw)
    scenes = make_tabletop_scenes(envs, **kw)
    tau = np.linspace(0, 1, N_WAYPOINTS)[None, :, None]
    S = np.stack([p.start for p in probs])[:, None]
    G = np.stack([p.goal for p in probs])[:, None]
    env = np.array([list(envs).index(p.env_index) for p in probs])
    clr = arm_clearance_multi(S + tau * (G - S), env, scenes)
    return float(np.mean(clr >= 0)), len(probs)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spheres", type=int, default=ARM_SPHERES)
    ap.add_argument("--boxes", type=int, default=ARM_BOXES)
    ap.add_argument("--size-scale", type=float, default=1.0)
    ap.add_argument("--envs", default="250-299")
    a = ap.parse_args()
    t0 = time.perf_counter()
    frac, n = straight_free(parse_env_range(a.envs), a.spheres, a.boxes, a.size_scale)
    print(json.dumps({"straight_free": frac, "problems": n, "spheres": a.spheres, "boxes": a.boxes,
                      "size_scale": a.size_scale, "seconds": round(time.perf_counter() - t0, 1)}))

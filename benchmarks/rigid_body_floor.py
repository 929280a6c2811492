"""The rigid body's trivial floor against the size of its L: the sweep that chose the body.

    python benchmarks/rigid_body_floor.py [--scales 1.0 1.5 1.9 2.0] [--json out.json]

For each scale s the L of ``lit_symplan.geometry.body.l_body_offsets`` with arms 0.15 s and
0.05 s (3:1, sphere spacing 0.05 s, radius rho unchanged) is the body; the 500 rigid held-out
problems (envs 250..299 x 10 pairs) are drawn for *that* body (both ends must be free), and the
floor is the percentage whose geodesic (straight in position, slerp in rotation, 64 poses) is
free under the dense swept-body check. Prints one JSON line per scale:
{"scale", "long_arm", "short_arm", "r_max", "floor", "queries", "seconds"}.
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

from lit_symplan.benchmark import make_scene
from lit_symplan.benchmark.rigid_problems import rigid_heldout_problems
from lit_symplan.geometry.body import l_body_offsets
from lit_symplan.geometry.pose_collision import pose_clearance
from lit_symplan.geometry.spaces import geodesic_trajectory

BASE_LONG_ARM, BASE_SHORT_ARM = 0.15, 0.05       # the uncalibrated L (s = 1)


def geodesic_floor(offsets: np.ndarray, envs=range(250, 300), pairs: int = 10) -> tuple[float, int]:
    """(floor %, number of problems) of geodesic interpolation for the body ``offsets`` (5, 3)."""
    problems = rigid_heldout_problems(envs=envs, pairs=pairs, offsets=offsets)
    free = []
    for e in sorted({p.env_index for p in problems}):
        mine = [p for p in problems if p.env_index == e]
        x = geodesic_trajectory(np.stack([p.start for p in mine]), np.stack([p.goal for p in mine]))
        free.append(pose_clearance(x, make_scene(e), offsets=offsets) >= 0)     # (pairs,)
    free = np.concatenate(free)
    return 100.0 * float(free.mean()), int(free.size)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scales", type=float, nargs="+",
                    default=[1.0, 1.5, 1.6, 1.7, 1.75, 1.8, 1.85, 1.875, 1.9, 1.925, 1.95, 2.0, 2.2])
    ap.add_argument("--json", default=None, help="also write the rows to this file")
    args = ap.parse_args(argv)
    rows = []
    for s in args.scales:
        t0 = time.perf_counter()
        off = l_body_offsets(BASE_LONG_ARM * s, BASE_SHORT_ARM * s)
        floor, n = geodesic_floor(off)
        rows.append(dict(scale=s, long_arm=round(BASE_LONG_ARM * s, 6),
                         short_arm=round(BASE_SHORT_ARM * s, 6),
                         r_max=round(float(np.linalg.norm(off, axis=1).max()), 4), floor=round(floor, 2),
                         queries=n, seconds=round(time.perf_counter() - t0, 2)))
        print(json.dumps(rows[-1]), flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()

"""Where and how deep the samples of a results file collide, for any state space.

    python benchmarks/collision_profile.py RESULTS.npz [RESULTS.npz ...]

Re-derives every waypoint's clearance from the file's scenes with its state space's own check
(each waypoint as a one-configuration path), then prints, per file: the free rate, the median
dense clearance of the samples that are not free and the share of them within 0.01 / 0.02 / 0.05
of free (scene units, metres for the arm: near misses that a repair could fix), the share of their
waypoints in collision, how often each part of the path collides (waypoint index in eighths), and
where the first collision falls.
Samples that collide only between waypoints (every waypoint free) are counted apart: those are
what the dense check adds over a waypoint check.
"""
from __future__ import annotations

import argparse

import numpy as np

from lit_symplan.eval.results import load_results, results_scene, results_space


def profile(path: str) -> dict:
    d = load_results(path)
    space, scene = results_space(d), results_scene(d)
    S = np.asarray(d["samples"], np.float64)
    Q, K, N = S.shape[:3]
    env = np.repeat(np.asarray(d["query_env"]), K * N)          # query_env holds the scene's row
    c = np.asarray(space.clearance(S.reshape(Q * K * N, 1, -1), env, scene)).reshape(Q, K, N)
    bad = ~np.asarray(d["free"])
    if not bad.any():
        return {"file": path, "free": 100.0, "not_free": 0}
    dense = np.asarray(d["clearance"])[bad]
    hit = c[bad] < 0
    by_part = [part.mean() for part in np.array_split(hit, 8, axis=-1)]     # eighths of the waypoints
    waypoint_hit = hit.any(-1)
    firsts = np.argmax(hit[waypoint_hit], -1)          # none when every failure is between waypoints
    return {"file": path, "free": 100 * float(np.mean(~bad)), "not_free": int(bad.sum()),
            "median_dense_clearance": float(np.median(dense)),
            "within": {t: float(np.mean(dense > -t)) for t in (0.01, 0.02, 0.05)},
            "waypoints_in_collision": float(hit.mean()),
            "between_waypoints_only": float(np.mean(~waypoint_hit)),
            "by_eighth": [float(x) for x in by_part],
            "first_hit_quartiles": [float(x) for x in np.quantile(firsts, [0.25, 0.5, 0.75])]
            if firsts.size else [float("nan")] * 3}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", nargs="+")
    args = ap.parse_args(argv)
    for path in args.results:
        r = profile(path)
        print(f"{r['file']}: {r['free']:.2f}% free, {r['not_free']} samples not free")
        if not r["not_free"]:
            continue
        w = " / ".join(f"{100 * v:.1f}" for v in r["within"].values())
        print(f"  not free: median dense clearance {r['median_dense_clearance']:+.4f}; within 0.01 / 0.02 / "
              f"0.05 of free {w}%; {100 * r['between_waypoints_only']:.2f}% collide only between waypoints")
        print(f"  {100 * r['waypoints_in_collision']:.1f}% of their waypoints in collision; by eighth of the "
              "path: " + " ".join(f"{100 * x:.0f}" for x in r["by_eighth"])
              + "%; first colliding waypoint, quartiles "
              + " / ".join(f"{x:.0f}" for x in r["first_hit_quartiles"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""What an arm results file's failing samples fail on: the scene, only themselves, only the joint limits.

    python benchmarks/arm_failure_parts.py RESULTS.npz [RESULTS.npz ...]

Each sample's dense check (``ArmJoints.clearance``: scene spheres, self pairs, joint limits) is
re-derived in its parts: with the self pairs (the full check), without them (the scene alone), and
the largest excursion past a joint limit. Prints, of the samples that are not free: the share that
leaves the limits anywhere, the share whose only fault is the limits, the share whose only fault is
self-contact, the share that hits the scene, and how deep those scene hits are (metres).
"""
from __future__ import annotations

import argparse

import numpy as np

from lit_symplan.constants import SPACING
from lit_symplan.eval.results import load_results, results_scene
from lit_symplan.geometry.arm_collision import arm_arrays, paths_clearance
from lit_symplan.geometry.compiled import batched_scene_arrays
from lit_symplan.geometry.panda import panda


def parts(path: str) -> dict:
    d = load_results(path)
    S = np.ascontiguousarray(np.asarray(d["samples"], np.float64))
    if S.shape[-1] != 7:
        raise ValueError(f"{path}: not an arm results file (states of dimension {S.shape[-1]})")
    Q, K, N, _ = S.shape
    P = S.reshape(Q * K, N, 7)
    env = np.repeat(np.asarray(d["query_env"]), K).astype(np.int64)
    arrs = batched_scene_arrays(results_scene(d))
    robot = list(arm_arrays())
    full = paths_clearance(P, env, float(SPACING), *robot, *arrs)
    robot[10] = np.zeros((0, 2), robot[10].dtype)                  # no self pairs and no wrist
    robot[11] = np.zeros((0, 0))                                    # term: the scene alone
    scene_only = paths_clearance(P, env, float(SPACING), *robot, *arrs)
    m = panda()
    over = np.maximum(np.maximum(m.lower - P, P - m.upper), 0.0).max(axis=(1, 2))
    bad = ~np.asarray(d["free"]).reshape(-1)
    derived = (full >= 0) & (over == 0)          # the check re-derived, not the file's word for it
    if np.any(derived == bad):
        raise ValueError(f"{path}: {int(np.sum(derived == bad))} samples' free flags differ from the dense "
                         f"check re-derived here (a stale or edited file)")
    hits = scene_only[bad & (scene_only < 0)]
    return {"file": path, "free": 100 * float(np.mean(~bad)), "not_free": int(bad.sum()),
            "limits_anywhere": float(np.mean(over[bad] > 0)), "max_excursion": float(over.max()),
            "limits_only": float(np.mean((over[bad] > 0) & (full[bad] >= 0))),
            "self_only": float(np.mean((scene_only[bad] >= 0) & (full[bad] < 0))),
            "scene": float(np.mean(scene_only[bad] < 0)),
            "scene_depth_q10_50_90": np.quantile(hits, [0.1, 0.5, 0.9]).tolist() if hits.size else [],
            "scene_within_1_2_5cm": [float(np.mean(hits > -t)) for t in (0.01, 0.02, 0.05)]
            if hits.size else []}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", nargs="+")
    for path in ap.parse_args(argv).results:
        r = parts(path)
        print(f"{r['file']}: {r['free']:.2f}% free, {r['not_free']} samples not free")
        if not r["not_free"]:
            continue
        print(f"  leave the joint limits: {100 * r['limits_anywhere']:.1f}% "
              f"(up to {r['max_excursion']:.3f} rad); "
              f"the limits their only fault: {100 * r['limits_only']:.1f}%; self-contact their only fault: "
              f"{100 * r['self_only']:.1f}%; hit the scene: {100 * r['scene']:.1f}%")
        if r["scene_depth_q10_50_90"]:
            q = " / ".join(f"{v:+.4f}" for v in r["scene_depth_q10_50_90"])
            w = " / ".join(f"{100 * v:.1f}" for v in r["scene_within_1_2_5cm"])
            print(f"  scene hits: depth quantiles 10 / 50 / 90 {q} m; within 1 / 2 / 5 cm of free {w}%")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

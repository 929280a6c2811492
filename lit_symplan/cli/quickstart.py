"""The README's main job on a small default: build a scene, print its statistics and the
straight-line free rate on the held-out problems (later stages extend this to train/evaluate).
"""
from __future__ import annotations

import argparse

import numpy as np


def main(argv=None, command: str = "quickstart") -> int:
    ap = argparse.ArgumentParser(prog="python -m lit_symplan quickstart", description=__doc__)
    ap.add_argument("--env", type=int, default=257, help="environment to describe")
    args = ap.parse_args(argv)
    from ..benchmark import heldout_problems, make_scene, problems_hash
    from ..constants import ROBOT_RADIUS
    from ..geometry.compiled import min_sdf_along_paths

    scene = make_scene(args.env)
    print(f"scene {args.env}:", ", ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}"
                                          for k, v in scene.summary().items()))
    problems = heldout_problems()
    free = []
    cache = {}
    for p in problems:
        sc = cache.setdefault(p.env_index, make_scene(p.env_index))
        free.append(min_sdf_along_paths(np.linspace(p.start, p.goal, 64), sc) >= ROBOT_RADIUS)
    print(f"held-out problems: {len(problems)} (hash {problems_hash(problems)[:12]})")
    print(f"straight line free rate: {100 * np.mean(free):.1f}%  (paper: 15.6%)")
    return 0

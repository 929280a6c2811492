"""Does an arm model read its scene? The same prior draws conditioned on the true scene and on another
environment's, both judged in the true scene.

    python benchmarks/arm_scene_swap.py --ckpt arm_base_yaw_local_cpu --envs 26,27,28,29 \
        [--pairs 10] [--samples 8]

The environments are swapped in pairs (the first with the third, the second with the fourth); each
query's samples (unguided, temperature 1, the given steps) use one generator seed for both scenes.
Prints the free rate with the true scene, with the swapped one and of the straight line, the paired
difference (bootstrap over the queries) and how far apart the two scenes' samples are (radians, the
largest joint, averaged over waypoints). Envs outside the held-out range are the training or
validation scenes, with the held-out pair generator's pairs.
"""
from __future__ import annotations

import argparse

import numpy as np
import torch

from lit_symplan import Planner
from lit_symplan.benchmark.streams import heldout_problems_for, scene_for
from lit_symplan.presets import checkpoint_path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ckpt", required=True)
    ap.add_argument("--envs", required=True, help="four environments, comma-separated")
    ap.add_argument("--pairs", type=int, default=10)
    ap.add_argument("--samples", type=int, default=8)
    ap.add_argument("--steps", type=int, default=8)
    args = ap.parse_args(argv)
    envs = [int(e) for e in args.envs.split(",")]
    if len(envs) != 4 or len(set(envs)) != 4:
        raise SystemExit(f"--envs needs four different environments, got {args.envs!r}")
    p = Planner.from_checkpoint(checkpoint_path(args.ckpt))
    space = p.space
    other = {envs[0]: envs[2], envs[2]: envs[0], envs[1]: envs[3], envs[3]: envs[1]}
    scenes = {e: scene_for(space, e) for e in envs}
    free = {"true": [], "swapped": [], "straight": []}
    apart = []
    for i, q in enumerate(heldout_problems_for(space, envs, args.pairs)):
        xs = {}
        for k, sc in (("true", scenes[q.env_index]), ("swapped", scenes[other[q.env_index]])):
            g = torch.Generator().manual_seed(1000 + i)
            xs[k] = p.sample(sc, q.start, q.goal, num_samples=args.samples, steps=args.steps, generator=g,
                             check_endpoints=False).double().numpy()
            free[k].append(space.clearance(xs[k], None, scenes[q.env_index]) >= 0)
        s, t = np.asarray(q.start, np.float64), np.asarray(q.goal, np.float64)
        line = s + np.linspace(0, 1, 64)[:, None] * (t - s)
        free["straight"].append(space.clearance(line[None], None, scenes[q.env_index]) >= 0)
        apart.append(np.abs(xs["true"] - xs["swapped"]).max(-1).mean())
    ft, fs = np.array(free["true"]).mean(1), np.array(free["swapped"]).mean(1)
    d = ft - fs
    bs = d[np.random.default_rng(0).integers(0, len(d), (10000, len(d)))].mean(1)
    print(f"free: true scene {100 * ft.mean():.2f}  swapped scene {100 * fs.mean():.2f}  "
          f"straight {100 * np.mean(free['straight']):.2f}")
    print(f"true - swapped: {100 * d.mean():+.2f} [{100 * np.quantile(bs, 0.025):+.2f}, "
          f"{100 * np.quantile(bs, 0.975):+.2f}] over {len(d)} queries")
    print(f"samples apart: {np.mean(apart):.3f} rad (largest joint, mean over waypoints)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

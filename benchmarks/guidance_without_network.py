"""The control for cost guidance: how far does guidance get with no network at all?

    python benchmarks/guidance_without_network.py [--prior-modes 8] [--prior-std 0.2] [--weight 0.5]
        [--smoothing S] [--out DIR]

Samples with a field that predicts zero velocity, so a "sample" is a prior draw (the straight
line plus the prior's noise: white, or the smooth bridge with ``--prior-modes K``) moved only by
``CollisionGuidance`` (the defaults of ``evaluate --guidance-weight``: constant schedule, margin
0.04, 16 final steps, smoothing 16; ``--smoothing 0`` for the raw gradient). The 8 "steps" are
then 8 guidance steps and the 16 final ones. Evaluated exactly as ``evaluate --ckpt`` on the 500
held-out problems (20 samples per query), written as a results.npz + metrics.json pair; the
learned rows of RESULTS.md sections 8.2 and 8.3 are read beside it.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch

from lit_symplan.cli.evaluate import write_run
from lit_symplan.eval.metrics import summarize
from lit_symplan.eval.protocol import evaluate_sampler, problem_set
from lit_symplan.eval.shape import results_shape
from lit_symplan.geometry.scene import Scene
from lit_symplan.objectives import FlowMatching
from lit_symplan.objectives.guidance import DEFAULT_SMOOTHING, CollisionGuidance


class ZeroFieldSampler:
    """``sample_batch`` of a planner whose field is identically zero (prior + guidance only)."""

    def __init__(self, objective: FlowMatching, name: str):
        self.objective, self.name = objective, name

    def sample_batch(
        self, scenes: Scene, start, goal, num_samples=20, steps=8, generator=None, guidance=None
    ):
        Q = start.shape[0]
        rows = torch.arange(Q).repeat_interleave(num_samples)
        sc = Scene(
            **{
                k: getattr(scenes, k)[rows]
                for k in (
                    "sphere_centers",
                    "sphere_radii",
                    "box_centers",
                    "box_half_extents",
                    "box_rotations",
                )
            },
            sphere_count=scenes.sphere_count[rows],
            box_count=scenes.box_count[rows],
        )

        def zero(x, t, *args):
            return torch.zeros_like(x)

        x = self.objective.sample(
            zero, sc, start[rows], goal[rows], steps=steps, generator=generator, guidance=guidance
        )
        return x.reshape(Q, num_samples, *x.shape[1:])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--prior-modes", type=int, default=None, help="bridge prior modes (default: white prior)")
    ap.add_argument("--prior-std", type=float, default=0.2, help="prior std (0.2, the checkpoints')")
    ap.add_argument("--weight", type=float, default=0.5, help="guidance weight (0: the bare prior)")
    ap.add_argument("--smoothing", type=float, default=DEFAULT_SMOOTHING, help="guidance smoothing (0: raw)")
    ap.add_argument("--envs", default="250-299")
    ap.add_argument("--out", default="outputs/guidance/no_network")
    args = ap.parse_args(argv)
    from lit_symplan.benchmark import parse_env_range

    problems, scenes = problem_set(parse_env_range(args.envs), 10)
    fm = FlowMatching(prior_std=args.prior_std, prior_modes=args.prior_modes)
    kind = "white" if args.prior_modes is None else f"bridge {args.prior_modes}"
    name = f"zero-field ({kind} prior, std {args.prior_std:g})"
    g = CollisionGuidance(weight=args.weight, smoothing=args.smoothing) if args.weight > 0 else None
    d = evaluate_sampler(
        ZeroFieldSampler(fm, name),
        problems,
        scenes,
        samples=20,
        steps=8,
        progress=False,
        name=name,
        sample_kwargs=None if g is None else {"guidance": g},
    )
    m = summarize(d)
    m["shape"] = results_shape(d)
    m.update(
        cell=name,
        config={
            "envs": args.envs,
            "pairs": 10,
            "samples": 20,
            "steps": 8,
            "seed": 0,
            "prior_modes": args.prior_modes,
            "prior_std": args.prior_std,
            "guidance": None if g is None else g.describe(),
        },
    )
    write_run(Path(args.out), d, m)
    print(
        json.dumps(
            {k: m[k] for k in ("planner_name", "free", "best_of_k", "seconds_per_query")}
            | {"roughness": m["shape"]["roughness"], "length_ratio": m["shape"]["length_ratio"]}
        )
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

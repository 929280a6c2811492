"""The floors every learned number is read against (Sec. 4.2).

* the straight line from start to goal (Table floors: 15.6% free), and
* the best untrained prior: samples of the flow's prior with no learned flow,
      x0 = linspace(s, g, 64) + eps,  eps_i ~ N(0, std^2 I) iid per waypoint,  x0_0 = s, x0_63 = g,
  (the same law as ``objectives.FlowMatching.prior``: the straight line plus isotropic noise with
  the endpoints pinned), scored over a grid of std and reported at the std with the highest
  best-of-K (the paper: best-of-20 15.8% against the reduced model's 87.2%).

Both are "samplers" with the learned planners' batch interface,
``sample_batch(scenes, start (Q,3), goal (Q,3), num_samples, steps, generator) -> (Q,K,64,3)``,
so they run through exactly the same protocol (protocol.py) as a trained model.
"""
from __future__ import annotations

import torch

from ..constants import N_WAYPOINTS

PRIOR_STDS = (0.005, 0.01, 0.02, 0.05, 0.1)


def straight_lines(start, goal, n: int = N_WAYPOINTS) -> torch.Tensor:
    """start, goal (Q, 3) -> (Q, n, 3) evenly spaced waypoints, exact endpoints."""
    s = torch.as_tensor(start)
    g = torch.as_tensor(goal, dtype=s.dtype)
    w = torch.linspace(0.0, 1.0, n, dtype=s.dtype, device=s.device)
    x = s[:, None, :] + w[None, :, None] * (g - s)[:, None, :]
    x[:, 0], x[:, -1] = s, g
    return x


class StraightLineSampler:
    """The straight line, K identical copies per query (deterministic)."""

    name = "straight"

    def sample_batch(self, scenes, start, goal, num_samples: int = 1, steps: int = 0, generator=None):
        x = straight_lines(torch.as_tensor(start, dtype=torch.float64),
                           torch.as_tensor(goal, dtype=torch.float64))
        return x[:, None].expand(-1, num_samples, -1, -1).clone()


class PriorSampler:
    """Untrained prior: straight line + N(0, std^2) per interior waypoint, endpoints pinned."""

    def __init__(self, std: float = 0.05):
        if not std >= 0:
            raise ValueError(f"prior std must be >= 0, got {std}")
        self.std = float(std)
        self.name = f"prior(std={self.std:g})"

    def sample_batch(self, scenes, start, goal, num_samples: int = 20, steps: int = 0, generator=None):
        s, g = torch.as_tensor(start, dtype=torch.float64), torch.as_tensor(goal, dtype=torch.float64)
        base = straight_lines(s, g)[:, None].expand(-1, num_samples, -1, -1)
        eps = torch.randn(base.shape, generator=generator, dtype=torch.float64) * self.std
        eps[:, :, 0] = 0.0
        eps[:, :, -1] = 0.0
        return base + eps


def compute_floors(problems, scenes: dict, samples: int = 20, seed: int = 0,
                   stds=PRIOR_STDS) -> dict:
    """Straight-line and best-untrained-prior numbers on exactly these problems.

    Returns {"straight": {free, best_of_k}, "prior": {std, free, best_of_k, grid: {std: {...}}}}.
    """
    from .metrics import best_of_k, free_rate
    from .protocol import evaluate_sampler
    line = evaluate_sampler(StraightLineSampler(), problems, scenes, samples=1, steps=0, seed=seed,
                            progress=False, kind="floor", warmup=False)
    grid = {}
    for std in stds:
        r = evaluate_sampler(PriorSampler(std), problems, scenes, samples=samples, steps=0, seed=seed,
                             progress=False, kind="floor", warmup=False)
        grid[f"{std:g}"] = {"free": free_rate(r["free"]), "best_of_k": best_of_k(r["free"])}
    best = max(grid, key=lambda k: (grid[k]["best_of_k"], grid[k]["free"]))
    return {"straight": {"free": free_rate(line["free"]), "best_of_k": best_of_k(line["free"])},
            "prior": {"std": float(best), **grid[best], "samples": int(samples), "grid": grid}}

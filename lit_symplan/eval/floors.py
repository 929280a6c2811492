"""The floors every learned number is read against (Sec. 4.2).

* the trivial floor: the state space's geodesic from start to goal (``StateSpace.geodesic``;
  the point mass's straight line, Table floors: 15.6% free; the rigid body's position line
  and rotation geodesic, Table replications: 4.8%), and
* the best untrained prior: samples of the flow's prior with no learned flow,
      x0 = exp(geodesic(s, g), eps),  eps_i ~ N(0, std^2 I) iid per interior waypoint,
  exactly ``objectives.prior.sample_prior`` (the paper's white prior; a pose's rotation part
  at the prior's default rotation std), scored over a grid of std and reported at the std
  with the highest best-of-K (the paper: best-of-20 15.8% against the reduced model's 87.2%).

Both are "samplers" with the learned planners' batch interface,
``sample_batch(scenes, start (Q,D), goal (Q,D), num_samples, steps, generator) -> (Q,K,64,D)``,
so they run through exactly the same protocol (protocol.py) as a trained model.
"""
from __future__ import annotations

import torch

from ..constants import N_WAYPOINTS
from ..geometry.spaces import Euclidean3, StateSpace
from ..objectives.prior import sample_prior
from .metrics import best_of_k, free_rate
from .protocol import evaluate_sampler

PRIOR_STDS = (0.005, 0.01, 0.02, 0.05, 0.1)


def _endpoints(start, goal):
    s = torch.as_tensor(start, dtype=torch.float64)
    return s, torch.as_tensor(goal, dtype=torch.float64)


class GeodesicSampler:
    """The space's geodesic, K identical copies per query (deterministic); named by the space's
    ``floor_name`` ("straight" for the point mass, "geodesic" for poses)."""

    def __init__(self, space: StateSpace = Euclidean3()):
        self.space = space
        self.name = space.floor_name

    def sample_batch(self, scenes, start, goal, num_samples: int = 1, steps: int = 0, generator=None):
        s, g = _endpoints(start, goal)
        return self.space.geodesic(s, g, N_WAYPOINTS)[:, None].expand(-1, num_samples, -1, -1).clone()


class PriorSampler:
    """Untrained prior: ``sample_prior`` (white noise of this std), endpoints pinned."""

    def __init__(self, std: float = 0.05, space: StateSpace = Euclidean3()):
        if not std >= 0:
            raise ValueError(f"prior std must be >= 0, got {std}")
        self.std, self.space = float(std), space
        self.name = f"prior(std={self.std:g})"

    def sample_batch(self, scenes, start, goal, num_samples: int = 20, steps: int = 0, generator=None):
        s, g = _endpoints(start, goal)
        Q, D = s.shape
        rep = (lambda x: x[:, None].expand(-1, num_samples, -1).reshape(Q * num_samples, D))
        x = sample_prior(rep(s), rep(g), self.std, None, N_WAYPOINTS, generator, space=self.space)
        return x.reshape(Q, num_samples, N_WAYPOINTS, D)


def compute_floors(problems, scenes: dict, samples: int = 20, seed: int = 0, stds=PRIOR_STDS,
                   space: StateSpace = Euclidean3(), progress: bool = False) -> dict:
    """The trivial-floor and best-untrained-prior numbers on exactly these problems.

    Returns {floor_name: {free, best_of_k}, "prior": {std, free, best_of_k, grid: {std: {...}}}},
    floor_name = ``space.floor_name``. ``progress``: one bar over the floors on stderr, saying how
    to skip them.
    """
    from tqdm.auto import tqdm
    kw = dict(steps=0, seed=seed, progress=False, kind="floor", warmup=False, space=space)
    with tqdm(total=1 + len(stds), desc="floors (skip them: --no-floors)", unit="floor", disable=not progress,
              leave=False) as bar:
        line = evaluate_sampler(GeodesicSampler(space), problems, scenes, samples=1, **kw)
        bar.update(1)
        grid = {}
        for std in stds:
            r = evaluate_sampler(PriorSampler(std, space), problems, scenes, samples=samples, **kw)
            grid[f"{std:g}"] = {"free": free_rate(r["free"]), "best_of_k": best_of_k(r["free"])}
            bar.update(1)
    best = max(grid, key=lambda k: (grid[k]["best_of_k"], grid[k]["free"]))
    return {space.floor_name: {"free": free_rate(line["free"]), "best_of_k": best_of_k(line["free"])},
            "prior": {"std": float(best), **grid[best], "samples": int(samples), "grid": grid}}

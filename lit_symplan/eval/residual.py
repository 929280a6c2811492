"""The non-equivariance residual of a trained field and the symmetrisation budget (Sec. 3.4, 5.4).

For a world field f(x, t, P) (``VelocityField`` / ``Planner.field``: world in, world out) and K
rigid motions T_k = (Q_k, tau_k), the average pulled back to the state is

    (Af)(x, P) = (1/K) sum_k Q_k^T f(T_k x, t, T_k P)                        (Eq. frame-averaging)

    r = ||f - Af|| / ||Af||                                                  (Eq. residual-def)

* action "so2": T_k rotates by theta_k = 2 pi k / K about the start-goal axis through m, which
  is exactly R_1(theta_k) in the reduced frame (Proposition 1), so A is the paper's projection
  onto C_K-equivariant fields and r is defined for every frame (world included).
* action "se3": T_k are K i.i.d. draws, Q_k Haar on SO(3), tau_k ~ N(0, translation_scale^2 I):
  a Monte Carlo estimate of the average over the whole group (the paper: world 0.0881,
  world + SE(3) augmentation 0.0181, reduced 0.0174).

Norms are Euclidean over the interior waypoints of all states (endpoints are pinned, their
velocities never move a sample). ``r`` is the literal pointwise ratio at the states, and
``budget_share = r^2 ||Af||^2 / ||f||^2`` is Proposition 4's bound as a share of ||f||^2 (the paper:
under 3e-4 for r = 0.017). On the orbit-closed state set (every state with its K moved copies) A
is an orthogonal projection and ||f||^2 = ||Af||^2 + ||f - Af||^2 holds exactly; ``r_orbit`` and
``orbit_identity_error`` report that measure, from the same K evaluations.

The documented states (``flow_states``): for held-out problems, x0 from the objective's prior and
the model's own Euler path x_{k+1} = x_k + v(x_k, k/steps) / steps, pinned, at t = k / steps,
k = 0..steps-1: exactly the states the sampler visits.
"""
from __future__ import annotations

import copy
import math

import numpy as np
import torch

from ..frames.equivariance import roll_about_query, transform_task
from ..geometry.scene import Scene
from ..geometry.se3 import random_rigid_motion

ACTIONS = ("so2", "se3")


def motions(action: str, start: torch.Tensor, goal: torch.Tensor, K: int,
            generator: torch.Generator | None = None, translation_scale: float = 0.5):
    """K motions [(Q (B,3,3), tau (B,3))] for the action (see module docstring)."""
    if K < 1:
        raise ValueError(f"K must be >= 1, got {K}")
    B, dtype = start.shape[0], start.dtype
    if action == "so2":
        out = []
        for k in range(K):
            theta = torch.full((B,), 2 * math.pi * k / K, dtype=dtype, device=start.device)
            out.append(roll_about_query(start, goal, theta))
        return out
    if action == "se3":
        out = []
        for _ in range(K):
            Q, tau = random_rigid_motion(generator, (B,), translation_scale=translation_scale, dtype=dtype)
            out.append((Q.to(start.device), tau.to(start.device)))
        return out
    raise ValueError(f"action must be one of {ACTIONS}, got {action!r}")


@torch.no_grad()
def pulled_back(field, task: dict, moves, bar=None) -> torch.Tensor:
    """(K, B, N, 3): Q_k^T f(T_k x, t, T_k P) for each motion (``bar``: a tqdm bar, one tick a motion)."""
    out = []
    for Q, tau in moves:
        moved = transform_task(task, Q, tau)
        v = field(moved["x"], moved["t"], moved["scene"], moved["start"], moved["goal"])
        out.append(torch.einsum("bji,bnj->bni", Q, v))               # Q^T v
        if bar is not None:
            bar.update(1)
    return torch.stack(out, 0)


@torch.no_grad()
def residual(field, task: dict, K: int = 9, action: str = "so2", generator: torch.Generator | None = None,
             translation_scale: float = 0.5, bar=None) -> dict:
    """r, the budget and the orbit decomposition for a world field on a batch of states.

    task: dict(x (B,64,3), t (B,), scene (torch Scene batched over B), start, goal (B,3)).
    bar: a tqdm bar ticked once per field evaluation (K + 1), or None.
    """
    x = task["x"]
    if x.dim() != 3 or x.shape[-1] != 3:
        raise ValueError(f"task['x'] must be (B, N, 3), got {tuple(x.shape)}")
    f = field(x, task["t"], task["scene"], task["start"], task["goal"])
    if bar is not None:
        bar.update(1)
    pb = pulled_back(field, task,
                     motions(action, task["start"], task["goal"], K, generator, translation_scale), bar)
    inner = slice(1, x.shape[1] - 1)
    f, pb = f[:, inner].double(), pb[:, :, inner].double()
    Af = pb.mean(0)
    n_f, n_Af, n_diff = f.norm(), Af.norm(), (f - Af).norm()
    r = float(n_diff / n_Af.clamp(min=1e-300))
    orbit_f2 = (pb ** 2).sum(-1).sum((-1, -2)).mean(0).sum()         # (1/K) sum_k ||f(T_k x)||^2
    orbit_var = ((pb - Af) ** 2).sum() / K                           # ||f - Af||^2 on the orbit
    ident = float((orbit_f2 - (n_Af ** 2 + orbit_var)).abs() / orbit_f2.clamp(min=1e-300))
    per_state = ((f - Af).flatten(1).norm(dim=1) / Af.flatten(1).norm(dim=1).clamp(min=1e-300))
    return {"action": action, "K": int(K), "states": int(x.shape[0]), "r": r,
            "budget_share": float((r ** 2) * n_Af ** 2 / n_f.clamp(min=1e-300) ** 2),
            "r_orbit": float(orbit_var.sqrt() / n_Af.clamp(min=1e-300)),
            "orbit_identity_error": ident,
            "r_per_state_median": float(per_state.median()),
            "norm_f": float(n_f), "norm_Af": float(n_Af)}


def _cat_scenes(scenes: list[Scene]) -> Scene:
    from dataclasses import fields
    kw = {}
    for f in fields(Scene):
        vals = [getattr(s, f.name) for s in scenes]
        kw[f.name] = None if vals[0] is None else torch.cat(vals, 0)
    return Scene(**kw)


@torch.no_grad()
def flow_states(field, prior, scene: Scene, start: torch.Tensor, goal: torch.Tensor, steps: int = 8,
                generator: torch.Generator | None = None) -> dict:
    """The states the Euler sampler visits: B queries -> a task of B * steps states.

    prior(start, goal, generator) -> x0 (B,64,3), e.g. ``planner.objective.prior``.
    """
    if steps < 1:
        raise ValueError(f"steps must be >= 1, got {steps}")
    x = prior(start, goal, generator)
    xs, ts = [], []
    for k in range(steps):
        t = torch.full((x.shape[0],), k / steps, dtype=x.dtype, device=x.device)
        xs.append(x)
        ts.append(t)
        x = x + field(x, t, scene, start, goal) / steps
        x[:, 0], x[:, -1] = start, goal
    return {"x": torch.cat(xs, 0), "t": torch.cat(ts, 0), "scene": _cat_scenes([scene] * steps),
            "start": start.repeat(steps, 1), "goal": goal.repeat(steps, 1)}


def heldout_task(envs=range(250, 255), pairs: int = 2, dtype=torch.float32, device="cpu",
                 clutter: int | None = None) -> dict:
    """Scenes and endpoints of held-out problems as a batched torch task (no states yet)."""
    from .protocol import problem_set
    problems, scenes = problem_set(envs, pairs, clutter=clutter)
    scene = Scene.stack([scenes[p.env_index] for p in problems]).to_torch(dtype=dtype, device=device)
    start = torch.tensor(np.stack([p.start for p in problems]), dtype=dtype, device=device)
    goal = torch.tensor(np.stack([p.goal for p in problems]), dtype=dtype, device=device)
    return {"scene": scene, "start": start, "goal": goal}


RESIDUAL_PROGRESS = "residual r (skip it: --no-residual)"     # the bar's label: this stage is minutes


def planner_residuals(planner, envs=range(250, 255), pairs: int = 2, steps: int = 8, Ks=(9, 32),
                      actions=ACTIONS, seed: int = 0, clutter: int | None = None,
                      progress: bool = False) -> list[dict]:
    """r for a ``Planner`` on its own flow states of held-out problems, for every K and action;
    ``progress``: a bar on stderr over the field evaluations (the flow's steps, then K + 1 each)."""
    from tqdm.auto import tqdm
    p = next(iter(planner.parameters()), None)
    dtype = torch.float64
    device = p.device if p is not None else torch.device("cpu")
    # float64 on a copy: r is a property of the trained weights, not of float32 rounding
    field = copy.deepcopy(planner.field).double() if hasattr(planner, "field") else planner
    base = heldout_task(envs, pairs, dtype=dtype, device=device, clutter=clutter)
    gen = torch.Generator().manual_seed(seed)        # CPU: the objectives draw their noise on the CPU
    total = steps + len(actions) * sum(int(K) + 1 for K in Ks)
    with tqdm(total=total, desc=RESIDUAL_PROGRESS, unit="eval", disable=not progress, leave=False) as bar:
        states = flow_states(field, planner.objective.prior, base["scene"], base["start"], base["goal"],
                             steps, gen)
        bar.update(steps)
        out = []
        for action in actions:
            for K in Ks:
                out.append(residual(field, states, K=K, action=action,
                                    generator=torch.Generator().manual_seed(seed + K), bar=bar))
    return out

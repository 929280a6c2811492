"""One reusable equivariance check (in the spirit of e3nn's ``assert_equivariant``).

For a world field f(x, t, scene, s, g) -> v and a rigid motion T = (Q, tau), Eq.
field-equivariance asks f(T x, t, T P) = Q f(x, t, P). ``equivariance_error`` returns

    max |f(T x, t, T P) - Q f(x, t, P)| / max |f(x, t, P)|

(infinite for a field that is zero on the task: a zero field is evidence of nothing), and
``axial_fraction`` says how much of a field lies along the start-goal axis (1 for a field whose
rotating part vanished, which is equivariant trivially).

and ``random_task`` draws small random problems (padded scenes included), so property tests
and diagnostics share one definition. All of them act through a state space
(``lit_symplan.geometry.spaces``): a motion moves states by ``space.act`` and velocities by
turning each of their 3-vectors, so the same checks serve the point mass and the posed body.
``roll_about_query`` builds the motions that act as a
chosen roll R_1(theta) in the reduced frame (Proposition 1 read backwards).
"""
from __future__ import annotations

import math

import torch

from ..geometry.frames import query_frame, roll, transform_scene
from ..geometry.scene import Scene
from ..geometry.se3 import apply_points, random_rotation
from ..geometry.spaces import Euclidean3, StateSpace, turn

R3 = Euclidean3()


def random_task(generator: torch.Generator, batch: int = 2, n_spheres: int = 3, n_boxes: int = 3,
                n_waypoints: int = 64, pad: int = 1, dtype=torch.float64, space: StateSpace = R3) -> dict:
    """A random task batch: x (B,N,dim), t (B,), scene batched with ``pad`` padded slots, start, goal."""
    def u(*shape, lo=-1.0, hi=1.0):
        return lo + (hi - lo) * torch.rand(*shape, generator=generator, dtype=dtype)
    S, K = n_spheres + pad, n_boxes + pad
    scene = Scene(u(batch, S, 3), u(batch, S, lo=0.05, hi=0.3), u(batch, K, 3),
                  u(batch, K, 3, lo=0.05, hi=0.25),
                  random_rotation(generator, (batch, K), dtype),
                  sphere_count=torch.full((batch,), n_spheres), box_count=torch.full((batch,), n_boxes))
    start, goal = u(batch, 3), u(batch, 3)
    goal = torch.where((goal - start).norm(dim=-1, keepdim=True) < 0.2, -start, goal)
    x = u(batch, n_waypoints, 3)
    x[:, 0], x[:, -1] = start, goal
    t = torch.rand(batch, generator=generator, dtype=dtype)
    x = space.random_states(generator, x)
    return dict(x=x, t=t, scene=scene, start=x[:, 0].clone(), goal=x[:, -1].clone())


def transform_task(task: dict, Q: torch.Tensor, tau: torch.Tensor, space: StateSpace = R3) -> dict:
    """T = (Q (B,3,3), tau (B,3)) on waypoints and endpoints (``space.act``) and on obstacles."""
    return dict(task, x=space.act(Q, tau, task["x"]), start=space.act(Q, tau, task["start"]),
                goal=space.act(Q, tau, task["goal"]), scene=transform_scene(task["scene"], Q, tau))


def _call(field, task):
    return field(task["x"], task["t"], task["scene"], task["start"], task["goal"])


@torch.no_grad()
def equivariance_error(field, task: dict, Q: torch.Tensor, tau: torch.Tensor,
                       space: StateSpace | None = None) -> float:
    """Relative max error of f(T x, t, T P) = Q f(x, t, P) (Q on each 3-vector of a velocity).

    space: the states' space (default the field's ``space``, else Euclidean3)."""
    space = getattr(field, "space", R3) if space is None else space
    v = _call(field, task)
    v_T = _call(field, transform_task(task, Q, tau, space))
    Qv = turn(Q, v)
    scale = v.abs().max()
    if not scale > 0:
        return math.inf
    return float((v_T - Qv).abs().max() / scale)


@torch.no_grad()
def axial_fraction(field, task: dict) -> float:
    """max |v_perp| / max |v| subtracted from 1, v_perp = the part of f normal to g - s."""
    v = _call(field, task)
    u = task["goal"] - task["start"]
    u = (u / u.norm(dim=-1, keepdim=True))[:, None]
    perp = v - (v * u).sum(-1, keepdim=True) * u
    return 1.0 - float(perp.norm(dim=-1).max() / v.norm(dim=-1).max().clamp(min=1e-300))


def assert_equivariant(field, task: dict, Q: torch.Tensor, tau: torch.Tensor, tol: float,
                       space: StateSpace | None = None) -> float:
    err = equivariance_error(field, task, Q, tau, space)
    assert err < tol, f"not equivariant: relative error {err:.3g} >= {tol:.3g}"
    return err


def roll_about_query(start: torch.Tensor, goal: torch.Tensor, theta: torch.Tensor):
    """(Q, tau) rotating by theta about the start-goal axis through m: R_1(theta) in the frame.

    start, goal: (B, 3) positions, or states whose first three numbers are positions."""
    R, m, _ = query_frame(start[:, :3], goal[:, :3])
    Q = R.transpose(-1, -2) @ roll(theta) @ R
    return Q, m - torch.einsum("bij,bj->bi", Q, m)


def motion_with_roll(start: torch.Tensor, goal: torch.Tensor, Q0: torch.Tensor, tau0: torch.Tensor,
                     theta: torch.Tensor):
    """A motion T = T0 o (roll about P's axis) with Phi_{TP} o T = R_1(theta) o Phi_P exactly.

    Proposition 1 gives Phi_{T0 P} o T0 = R_1(theta0) o Phi_P; pre-composing a roll by
    theta - theta0 about P's own axis leaves T P = T0 P and turns the residual into theta.
    start, goal: positions or states (their first three numbers).
    """
    start, goal = start[:, :3], goal[:, :3]
    R, m, _ = query_frame(start, goal)
    s1, g1 = apply_points(Q0, tau0, start), apply_points(Q0, tau0, goal)
    R1, _, _ = query_frame(s1, g1)
    M = R1 @ Q0 @ R.transpose(-1, -2)                     # = R_1(theta0)
    theta0 = torch.atan2(M[:, 2, 1], M[:, 1, 1])
    Qr, taur = roll_about_query(start, goal, theta - theta0)
    return Q0 @ Qr, apply_points(Q0, tau0, taur)


"""Cost guidance while sampling (as in Motion Planning Diffusion, Carvalho et al. 2023): an
option, never the default, and never used for the paper's cells.

At each Euler step the velocity is corrected by the gradient of a cost C on the current
waypoints, weighted by a schedule over flow time t:

    x_{k+1} = x_k + dt * ( v(x_k, t_k | P) - w(t_k) * grad_x C(x_k) ),   t_k = k dt

The default cost is the collision hinge on the exact differentiable SDF (geometry/sdf.py),

    C(x) = sum_p max(0, rho + margin - sdf(p)),   p over the waypoints (and segment midpoints),

whose gradient is -grad sdf (unit length) at every point closer than ``margin`` to contact:
each step moves a penetrating point outwards by dt * w(t). Because sdf(T p | T O) = sdf(p | O)
for a rigid motion T, the gradient turns with the scene and the guided sampler stays
equivariant whenever the field is (tests/objectives/test_guidance_equivariance.py); a cost
that reads world coordinates (the negative control there) breaks that.

Every state space (``CollisionGuidance``): the hinge is summed over the robot's body points
p_k(x) with their sphere radii (``StateSpace.body_points`` / ``body_radii``: the point itself, the
rigid body's five sphere centres, the arm's 37 moving spheres), and its gradient is taken in the
space's tangent through the space's own map (``StateSpace.collision_cost``: forward kinematics
and the sphere Jacobian for the arm, the pose for the rigid body), so the correction is a
velocity of the space and a step follows ``expmap``. A generic ``CostGuidance`` reads waypoints
as points and acts on the point mass only.

``final_steps`` adds that many guidance-only steps at t = 1 after the last Euler step (each
of length dt, no network evaluation): the last Euler step otherwise leaves the final
waypoints with no correction at all. ``weight_at`` uses the schedule at t = 1 for them.

``smoothing`` s > 0 replaces the raw gradient g by the Sobolev (H^1) gradient
(I + s A)^{-1} g, A = tridiag(-1, 2, -1) over the interior waypoints (the matrix whose inverse
preconditions CHOMP): a push on one colliding waypoint is spread over about sqrt(s) neighbours
on each side, so the path bends as a whole instead of kinking, while a gradient that is
already smooth passes nearly unchanged. The operator acts on the waypoint index and not on the
coordinates, so it commutes with every rigid motion and the guided sampler stays equivariant.

``clip`` R > 0 (off by default) is a trust region on each waypoint: the correction's tangent norm
at a waypoint is capped at R, |c_n| <= R (its direction kept), so one step of length dt moves
a waypoint by at most dt R through the guidance. The arm's correction is the sum of the sphere
Jacobian's pulls of up to 37 spheres, so its joint-space size grows with how many spheres are
inside the margin and with their lever arms; unbounded, a larger weight overshoots (RESULTS.md
13, "Guidance for the arm, one knob at a time"). The cap acts after the smoothing and on the
final steps too. The norm is the tangent's Euclidean one: for the point mass it commutes with
rotations, and for the arm with turns about the base axis (they shift q1 only), so the guided
sampler stays equivariant.

``limits`` L > 0 and ``self_contact`` (both off by default) put the arm's two other ways of failing
the dense check into the cost (RESULTS.md 13, "Guidance for the arm: joint limits and self-contact"):

    C(x) = hinge(x) + [self] sum_pairs c_eps(|c_a - c_b| - r_a - r_b) + L sum_n sum_j limit_j(x_n),

the self pairs those of the scene check with CHOMP's cost c_eps at eps = ``margin``
(``StateSpace.collision_cost``'s ``self_eps``; slope -1 at contact, as the hinge's), and limit_j
the hinge on the joint box shrunk by ``limits_margin`` radians (``StateSpace.limits_cost``) at the
waypoints only (the box is convex and the check interpolates joint-linearly, so midpoints of
waypoints inside it are inside it). The limits are the world's: the guidance acts on world states,
and a frame's shifted q1 (``frames.base_yaw``) is never compared with them. They break the
base-turn equivariance exactly where the turn is partial (q1 near its limits), and nowhere else.

    g = CollisionGuidance(weight=1.0)            # constant schedule, margin 0.04, 16 final steps,
                                                 # smoothing 16 (smoothing=0: the raw gradient)
    x = planner.sample(scene, s, g_, num_samples=20, steps=8, guidance=g)
"""
from __future__ import annotations

import math
from typing import Callable, Optional, Union

import numpy as np
import torch

from ..constants import ROBOT_RADIUS
from ..geometry.sdf import sdf
from ..geometry.spaces import Euclidean3

DEFAULT_MARGIN = 0.04        # the defaults: the best of a small probe on envs 250-259 (RESULTS.md 8.2)
DEFAULT_SCHEDULE = "constant"
DEFAULT_FINAL_STEPS = 16
DEFAULT_SMOOTHING = 16.0     # picked on validation envs 240-249 (0, 4, 16, 64 x weights 0.5, 1, 2)
# radians: the band inside the joint box where the limits hinge starts; a final guidance step
# moves a joint by ~dt x 0.15 = 0.02 rad at w 1 (RESULTS.md 13), so 0.05 holds more than two
DEFAULT_LIMITS_MARGIN = 0.05

# w(t) = weight * shape(t), t in [0, 1] (0 at the prior, 1 at the data)
SCHEDULES: dict[str, Callable[[float], float]] = {
    "constant": lambda t: 1.0,
    "linear": lambda t: t,                 # nothing at the prior, full weight at the data
    "quadratic": lambda t: t * t,          # late: leave the early, scene-choosing steps alone
    "decreasing": lambda t: 1.0 - t,       # early only
}


def _check_nonnegative(name: str, v) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
        raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
    return float(v)


def collision_hinge(x: torch.Tensor, scene, rho: float = ROBOT_RADIUS, margin: float = DEFAULT_MARGIN,
                    midpoints: bool = True) -> torch.Tensor:
    """sum over points of max(0, rho + margin - sdf): x (B, N, 3), scene batched over B -> (B,).

    With ``midpoints`` the segment midpoints count too (the dense check reads the polyline,
    not only its vertices)."""
    pts = torch.cat([x, 0.5 * (x[:, 1:] + x[:, :-1])], dim=1) if midpoints else x
    d = sdf(pts, scene, validate=False)
    return torch.relu(rho + margin - d).sum(-1)


class CostGuidance:
    """Guidance by the gradient of ``cost(x, scene) -> (B,)`` (any differentiable function of
    the world waypoints), with weight ``weight * schedule(t)``.

    schedule: a name in ``SCHEDULES`` or a callable t -> factor >= 0 (checked on a grid of t).
    final_steps: guidance-only steps after the last Euler step (module docstring).
    smoothing: s >= 0 of the Sobolev gradient (I + s A)^{-1} g (module docstring); 0 = raw gradient.
    clip: None (off) or R > 0, the cap on the correction's tangent norm at each waypoint (module
    docstring).
    """

    def __init__(self, cost: Callable, weight: float, schedule: Union[str, Callable] = "constant",
                 final_steps: int = 0, name: str = "cost", smoothing: float = 0.0,
                 clip: Optional[float] = None):
        if not callable(cost):
            raise ValueError(f"cost must be callable (x, scene) -> (B,), got {type(cost).__name__}")
        self.cost = cost
        self.weight = _check_nonnegative("guidance weight", weight)
        if isinstance(final_steps, bool) or not isinstance(final_steps, int) or final_steps < 0:
            raise ValueError(f"final_steps must be an integer >= 0, got {final_steps!r}")
        self.final_steps = int(final_steps)
        self.smoothing = _check_nonnegative("guidance smoothing", smoothing)
        if clip is not None and (isinstance(clip, bool) or not isinstance(clip, (int, float))
                                 or not math.isfinite(clip) or clip <= 0):
            raise ValueError(f"guidance clip must be None (off) or a finite number > 0, got {clip!r}")
        self.clip = None if clip is None else float(clip)
        self._sobolev = None                     # ((n, dtype, device), (I + s A)^{-1}), built on first use
        self.schedule_name, self.schedule = self._schedule(schedule)
        self.name = str(name)

    @staticmethod
    def _schedule(schedule):
        if isinstance(schedule, str):
            if schedule not in SCHEDULES:
                raise ValueError(f"unknown guidance schedule {schedule!r}; choose from {sorted(SCHEDULES)} "
                                 f"or pass a callable t -> factor")
            return schedule, SCHEDULES[schedule]
        if not callable(schedule):
            raise ValueError(f"guidance schedule must be a name or a callable, got {type(schedule).__name__}")
        for i in range(11):
            f = schedule(i / 10)
            if isinstance(f, bool) or not isinstance(f, (int, float)) or not math.isfinite(f) or f < 0:
                raise ValueError(f"guidance schedule({i / 10:g}) = {f!r}: it must give a finite number >= 0 "
                                 f"for every t in [0, 1]")
        return getattr(schedule, "__name__", "custom"), schedule

    def __repr__(self) -> str:
        extra = f", final_steps={self.final_steps}" if self.final_steps else ""
        extra += f", smoothing={self.smoothing:g}" if self.smoothing else ""
        extra += f", clip={self.clip:g}" if self.clip is not None else ""
        return (f"{type(self).__name__}({self.name}, weight={self.weight:g}, "
                f"schedule={self.schedule_name!r}{extra})")

    def describe(self) -> dict:
        """Plain-data settings (metrics.json's config.guidance)."""
        return {"cost": self.name, "weight": self.weight, "schedule": self.schedule_name,
                "final_steps": self.final_steps, "smoothing": self.smoothing, "clip": self.clip}

    def weight_at(self, t: float) -> float:
        return self.weight * float(self.schedule(float(t)))

    def gradient(self, x: torch.Tensor, scene) -> torch.Tensor:
        """grad_x of the summed cost (B, N, 3), endpoints zero; gradients on even under no_grad."""
        with torch.enable_grad():
            xg = x.detach().requires_grad_(True)
            c = self.cost(xg, scene)
            if c.shape != x.shape[:1]:
                raise ValueError(f"guidance cost must return one value per sample {tuple(x.shape[:1])}, "
                                 f"got {tuple(c.shape)}")
            (g,) = torch.autograd.grad(c.sum(), xg)
        g = torch.nan_to_num(g.detach(), nan=0.0, posinf=0.0, neginf=0.0)
        g[:, 0] = 0
        g[:, -1] = 0
        return g

    def smooth(self, g: torch.Tensor) -> torch.Tensor:
        """(I + s A)^{-1} g over the interior waypoints (B, N, 3); g itself at s = 0."""
        if self.smoothing == 0:
            return g
        n = g.shape[1] - 2
        key = (n, g.dtype, g.device)
        if self._sobolev is None or self._sobolev[0] != key:
            A = 2 * torch.eye(n, dtype=torch.float64) - torch.diag(torch.ones(n - 1, dtype=torch.float64), 1)
            A = A - torch.diag(torch.ones(n - 1, dtype=torch.float64), -1)
            M = torch.linalg.inv(torch.eye(n, dtype=torch.float64) + self.smoothing * A)
            self._sobolev = (key, M.to(device=g.device, dtype=g.dtype))
        out = g.clone()
        out[:, 1:-1] = torch.einsum("ij,bjc->bic", self._sobolev[1], g[:, 1:-1])
        return out

    def bound(self, c: torch.Tensor) -> torch.Tensor:
        """c (B, N, tangent_dim) with each waypoint's norm capped at ``clip`` (c itself when off)."""
        if self.clip is None:
            return c
        n = c.norm(dim=-1, keepdim=True)
        return c * (self.clip / n.clamp_min(torch.finfo(c.dtype).tiny)).clamp(max=1.0)

    def check_space(self, space) -> None:
        """ValueError unless this guidance can act in ``space``: a cost of waypoints as points
        acts on the point mass's R^3 only (``CollisionGuidance`` acts on every space)."""
        if space is not None and space != Euclidean3():
            raise ValueError(f"{type(self).__name__}'s cost reads waypoints as points (R^3), not {space!r}: "
                             f"use CollisionGuidance, which acts through the space's own body points")

    def gradient_in(self, x: torch.Tensor, scene, space=None) -> torch.Tensor:
        """The cost's gradient in the space's tangent (B, N, tangent_dim), endpoints zero."""
        self.check_space(space)
        return self.gradient(x, scene)

    def correction(self, x: torch.Tensor, t: float, scene, space=None) -> torch.Tensor:
        """The velocity correction -w(t) S grad C(x) (B, N, tangent_dim) in ``space`` (the point
        mass's when None), S the smoothing, each waypoint's norm capped at ``clip`` when set; zero
        without any computation at w = 0."""
        w = self.weight_at(t)
        if w == 0:
            td = x.shape[-1] if space is None else space.tangent_dim
            return x.new_zeros(*x.shape[:-1], td)
        return self.bound(-w * self.smooth(self.gradient_in(x, scene, space)))

    def finish(self, x: torch.Tensor, dt: float, scene, space=None) -> torch.Tensor:
        """``final_steps`` guidance-only steps of length dt at t = 1 (endpoints untouched), each
        along the space's exponential map (x + dt u for the point mass)."""
        space = Euclidean3() if space is None else space
        for _ in range(self.final_steps):
            x = space.expmap(x, dt * self.correction(x, 1.0, scene, space))
        return x


class CollisionGuidance(CostGuidance):
    """``CostGuidance`` with the collision hinge on the exact SDF (``collision_hinge``).

    compiled (default True): the hinge's gradient in closed form by a numba kernel
    (``geometry.point_costs``), equal to the autograd gradient of ``collision_hinge`` (a test checks
    it) and several times cheaper on a CPU; False uses torch autograd (any device).
    limits: L >= 0, the weight of the joint-limit hinge (0: off); limits_margin its band (radians).
    self_contact: add the robot's self pairs at eps = margin (module docstring). Both need a space
    that has them (the arm)."""

    def __init__(self, weight: float, schedule: Union[str, Callable] = DEFAULT_SCHEDULE,
                 margin: float = DEFAULT_MARGIN, rho: float = ROBOT_RADIUS, midpoints: bool = True,
                 final_steps: int = DEFAULT_FINAL_STEPS, compiled: bool = True,
                 smoothing: float = DEFAULT_SMOOTHING, clip: Optional[float] = None, limits: float = 0.0,
                 limits_margin: float = DEFAULT_LIMITS_MARGIN, self_contact: bool = False):
        self.margin = _check_nonnegative("guidance margin", margin)
        self.limits = _check_nonnegative("guidance limits weight", limits)
        self.limits_margin = _check_nonnegative("guidance limits margin", limits_margin)
        if not isinstance(self_contact, bool):
            raise ValueError(f"guidance self_contact must be True or False, got {self_contact!r}")
        self.self_contact = self_contact
        self.rho = _check_nonnegative("rho", rho)
        self.midpoints, self.compiled = bool(midpoints), bool(compiled)
        self._arrays = None                      # (scene, its numba arrays): one conversion per sampling call
        super().__init__(self._hinge, weight, schedule, final_steps, name="collision", smoothing=smoothing,
                         clip=clip)

    def _hinge(self, x, scene):
        return collision_hinge(x, scene, self.rho, self.margin, self.midpoints)

    def _scene_arrays(self, scene, rows: int):
        from ..geometry.compiled import batched_scene_arrays
        if self._arrays is None or self._arrays[0] is not scene:
            self._arrays = (scene, batched_scene_arrays(scene))
        arrs = self._arrays[1]
        if arrs[0].shape[0] != rows:
            raise ValueError(f"scene is batched over {arrs[0].shape[0]} rows, the samples over {rows}")
        return arrs

    def check_space(self, space) -> None:
        if not self.compiled and space is not None and space != Euclidean3():
            raise ValueError(f"CollisionGuidance(compiled=False) differentiates R^3 waypoints by autograd; "
                             f"{space!r} needs the compiled form (its body points' pull-back)")
        space = Euclidean3() if space is None else space
        if self.limits and space.bounds() is None:
            raise ValueError(f"guidance limits need a space with joint limits (the arm), not {space!r}")
        if self.self_contact and not space.touches_itself:
            raise ValueError(f"guidance self-contact needs a robot that can touch itself (the arm), "
                             f"not {space!r}")

    def _states(self, x: torch.Tensor, space) -> np.ndarray:
        """(B, M, dim) float64: the waypoints, then (with ``midpoints``) the geodesic midpoints."""
        xd = x.detach().to("cpu", torch.float64)
        if self.midpoints:
            xd = torch.cat([xd, space.interpolate(xd[:, :-1], xd[:, 1:], xd.new_tensor(0.5))], dim=1)
        return np.ascontiguousarray(xd.numpy())

    def _points(self, states: np.ndarray, scene, space, rows: int):
        """(cost (B, M), tangent gradient (B, M, tangent_dim)) of the hinge at the states' body points."""
        from ..geometry.point_costs import HINGE  # numba's module: imported at the first guided call
        return space.collision_cost(states, self._scene_arrays(scene, rows), HINGE, self.margin, rho=self.rho,
                                    self_eps=self.margin if self.self_contact else 0.0)

    def _limits(self, states: np.ndarray, n: int, space):
        """(cost (B,), gradient (B, n, tangent_dim)) of L x the limits hinge at the n waypoints."""
        c, g = space.limits_cost(states[:, :n], self.limits_margin)
        return self.limits * c.sum(1), self.limits * g

    def value(self, x: torch.Tensor, scene, space=None) -> np.ndarray:
        """C(x) (B,) float64: the hinge summed over the body points of the waypoints (and midpoints),
        with the self pairs and the limits when they are on."""
        self.check_space(space)
        space = Euclidean3() if space is None else space
        states = self._states(x, space)
        c = self._points(states, scene, space, x.shape[0])[0].sum(1)
        return c + self._limits(states, x.shape[1], space)[0] if self.limits else c

    def gradient_in(self, x: torch.Tensor, scene, space=None) -> torch.Tensor:
        """grad C in the space's tangent (B, N, tangent_dim), endpoints zero: the hinge's gradient
        at each body point, carried to the tangent by the space's own map
        (``StateSpace.collision_cost``); a midpoint's gradient is split equally onto its two
        waypoints (exact for the linear spaces, R^3 and the joint angles; for poses up to terms
        that vanish with the segment's turn, as CHOMP splits its midpoint terms)."""
        self.check_space(space)
        space = Euclidean3() if space is None else space
        if not self.compiled:
            return self.gradient(x, scene)
        states = self._states(x, space)
        _, gt = self._points(states, scene, space, x.shape[0])
        n = x.shape[1]
        g = gt[:, :n].copy()
        if self.midpoints:
            gm = 0.5 * gt[:, n:]
            g[:, 1:] += gm
            g[:, :-1] += gm
        if self.limits:
            g += self._limits(states, n, space)[1]
        g[:, 0] = 0
        g[:, -1] = 0
        return torch.from_numpy(g).to(device=x.device, dtype=x.dtype)

    def gradient(self, x: torch.Tensor, scene) -> torch.Tensor:
        """The point mass's gradient (B, N, 3) (``gradient_in`` for any space)."""
        if not self.compiled:
            return super().gradient(x, scene)
        return self.gradient_in(x, scene)

    def __repr__(self) -> str:
        extra = f", limits={self.limits:g}, limits_margin={self.limits_margin:g}" if self.limits else ""
        extra += ", self_contact=True" if self.self_contact else ""
        return super().__repr__()[:-1] + f", margin={self.margin:g}{extra})"

    def describe(self) -> dict:
        """Plain-data settings (metrics.json's config.guidance)."""
        return {**super().describe(), "cost": "collision_hinge", "margin": self.margin,
                "midpoints": self.midpoints, "compiled": self.compiled, "limits": self.limits,
                "limits_margin": self.limits_margin, "self_contact": self.self_contact}


def check_guidance(guidance: Optional[CostGuidance], space=None) -> Optional[CostGuidance]:
    """guidance itself (a CostGuidance or None); ValueError for anything else, or for a guidance
    that cannot act in ``space`` (``CostGuidance.check_space``: a cost of points needs R^3)."""
    if guidance is None:
        return None
    if not isinstance(guidance, CostGuidance):
        raise ValueError(f"guidance must be a CostGuidance (e.g. CollisionGuidance(weight=1.0)) or None, "
                         f"got {type(guidance).__name__}")
    guidance.check_space(space)
    return guidance

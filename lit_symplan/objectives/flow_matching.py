"""Conditional flow matching (Lipman et al. 2023) with the geodesic path (paper Sec. 3.1), on
the field's state space (Riemannian FM, Chen & Lipman 2024; ``lit_symplan.geometry.spaces``):

    x_t = exp_x0(t log_x0(x1)),   u_t = log_x0(x1),   t ~ U[0, 1],  x0 ~ prior(s, g)
    loss = E || v(x_t, t | P) - u_t ||^2   over interior waypoints (endpoints are pinned)
    sample: x_{k+1} = exp_xk((1/steps) v(x_k, k/steps | P)), endpoints re-pinned, k = 0..steps-1

On the point mass that is x_t = (1 - t) x0 + t x1, u_t = x1 - x0 and the plain Euler step. On
poses the tangent is (v, omega) (spatial angular velocity) and ``rot_weight`` weighs the
angular part of the loss; ``prior_rot_std`` is the prior's angular noise (radians).

The prior is the paper's white noise around the line, or with ``prior_modes = K`` the smooth
bridge of ``prior.bridge_prior`` (an option; see that module for why it matters).

Training times are uniform (the paper), or with ``time_sampling="logit_normal"`` t = sigmoid(u),
u ~ N(logit_mean, logit_std^2) (Esser et al. 2024), which trains more often at mid t, where a
sample's route around the obstacles is decided, and less at the ends. Sampling is unchanged.

``clearance_weight = alpha > 0`` (a probe; point mass only) weighs each interior waypoint's error
by 1 + alpha exp(-d(x1_i)_+ / clearance_scale), more where the expert passes close to an obstacle
(``objectives.weighting``), normalised to mean weight 1 over the batch.

``field`` is a ``VelocityField`` (world in, world out); the frame is entirely its business.
"""
from __future__ import annotations

import torch

from ..constants import N_WAYPOINTS
from .base import one_time
from .guidance import check_guidance
from .prior import (
    DEFAULT_PRIOR_ROT_STD,
    DEFAULT_PRIOR_STD,
    R3,
    check_prior_modes,
    check_prior_std,
    check_steps,
    check_temperature,
    interior_mask,
    pin,
    sample_prior,
    space_of,
)
from .weighting import check_clearance_weighting, clearance_weights

TIME_SAMPLINGS = ("uniform", "logit_normal")


class FlowMatching:
    def __init__(self, steps: int = 8, prior_std: float = DEFAULT_PRIOR_STD, prior_modes: int | None = None,
                 prior_rot_std: float = DEFAULT_PRIOR_ROT_STD, rot_weight: float = 1.0,
                 time_sampling: str = "uniform", logit_mean: float = 0.0, logit_std: float = 1.0,
                 clearance_weight: float = 0.0, clearance_scale: float = 0.05):
        self.steps = check_steps(steps)
        self.clearance_weight, self.clearance_scale = check_clearance_weighting(clearance_weight,
                                                                                clearance_scale)
        self.prior_std = check_prior_std(prior_std)
        self.prior_modes = check_prior_modes(prior_modes)
        self.prior_rot_std = check_prior_std(prior_rot_std)
        if not rot_weight > 0:
            raise ValueError(f"rot_weight must be > 0, got {rot_weight}")
        self.rot_weight = float(rot_weight)
        if time_sampling not in TIME_SAMPLINGS:
            raise ValueError(f"time_sampling must be one of {TIME_SAMPLINGS}, got {time_sampling!r}")
        if not logit_std > 0:
            raise ValueError(f"logit_std must be > 0, got {logit_std}")
        self.time_sampling = time_sampling
        self.logit_mean, self.logit_std = float(logit_mean), float(logit_std)

    def __repr__(self) -> str:
        modes = "" if self.prior_modes is None else f", prior_modes={self.prior_modes}"
        rot = (f", prior_rot_std={self.prior_rot_std}, rot_weight={self.rot_weight}"
               if (self.prior_rot_std, self.rot_weight) != (DEFAULT_PRIOR_ROT_STD, 1.0) else "")
        times = "" if self.time_sampling == "uniform" else (
            f", time_sampling='logit_normal', logit_mean={self.logit_mean}, logit_std={self.logit_std}")
        weights = "" if not self.clearance_weight else (
            f", clearance_weight={self.clearance_weight}, clearance_scale={self.clearance_scale}")
        return f"FlowMatching(steps={self.steps}, prior_std={self.prior_std}{modes}{rot}{times}{weights})"

    def sample_times(self, n: int, dtype: torch.dtype,
                     generator: torch.Generator | None = None) -> torch.Tensor:
        """n training times in (0, 1): uniform, or logit-normal (see the module docstring)."""
        if self.time_sampling == "uniform":
            return torch.rand(n, generator=generator, dtype=dtype)
        u = torch.randn(n, generator=generator, dtype=torch.float64) * self.logit_std + self.logit_mean
        return torch.sigmoid(u).to(dtype)

    def prior(self, start, goal, generator: torch.Generator | None = None, space=R3,
              temperature: float = 1.0) -> torch.Tensor:
        """x0 (B, 64, dim): the geodesic + white N(0, prior_std^2) noise on interior waypoints,
        or + the smooth bridge when ``prior_modes`` is set; ``temperature`` scales both stds
        (the same draws, shrunk towards the geodesic)."""
        return sample_prior(start, goal, self.prior_std * temperature, self.prior_modes, N_WAYPOINTS,
                            generator, space, self.prior_rot_std * temperature)

    @staticmethod
    def sample_path(x0: torch.Tensor, x1: torch.Tensor, t: torch.Tensor, space=R3):
        """x0, x1 (B, N, dim), t (B,) -> (x_t, target = log_x0(x1) (B, N, tangent_dim))."""
        return space.interpolate(x0, x1, t[:, None, None]), space.logmap(x0, x1)

    def training_prior(self, batch: dict, generator: torch.Generator | None, space) -> torch.Tensor:
        """x0 the loss pairs with ``batch["paths"]``: an independent prior draw (``Reflow``
        overrides it with the coupled draw the batch carries)."""
        return self.prior(batch["start"], batch["goal"], generator, space)

    def loss(self, field, batch: dict, generator: torch.Generator | None = None, space=None) -> torch.Tensor:
        space = space_of(field, space)
        x1, s, g = batch["paths"], batch["start"], batch["goal"]
        x0 = self.training_prior(batch, generator, space)
        t = self.sample_times(x1.shape[0], x1.dtype, generator).to(x1.device)
        x_t, target = self.sample_path(x0, x1, t, space)
        v = field(x_t, t, batch["scene"], s, g)
        w = interior_mask(x1.shape[1], x1.dtype, x1.device)
        err = space.scale_tangent((v - target) ** 2, 1.0, self.rot_weight)
        if self.clearance_weight:                    # weights normalised to mean 1 over the batch
            w = w * clearance_weights(x1, batch["scene"], self.clearance_weight, self.clearance_scale)
            return (err * w).sum() / (w.sum() * space.tangent_dim)
        return (err * w).sum() / (w.sum() * x1.shape[0] * space.tangent_dim)

    @torch.no_grad()
    def sample(self, field, scene, start, goal, steps: int | None = None,
               generator: torch.Generator | None = None, x0: torch.Tensor | None = None,
               guidance=None, space=None, temperature: float = 1.0) -> torch.Tensor:
        """Euler integration on the manifold from the prior: (B, 64, dim) world trajectories,
        endpoints exact. x0 (B, 64, dim), optional: start from this prior sample instead.
        temperature: the prior's stds times this (``check_temperature``; 1 = the trained prior).
        guidance: optional ``objectives.guidance.CostGuidance`` (``CollisionGuidance`` in every
        space), whose correction -w(t) grad C(x), a tangent vector of the space, is added to the
        velocity at every step (never the default)."""
        space = space_of(field, space)
        steps = self.steps if steps is None else check_steps(steps)
        guidance = check_guidance(guidance, space)
        temperature = check_temperature(temperature, given_x0=x0 is not None)
        x = self.prior(start, goal, generator, space, temperature) if x0 is None else pin(x0, start, goal)
        dt = 1.0 / steps
        for k in range(steps):
            t = one_time(k * dt, x.shape[0], x)
            v = field(x, t, scene, start, goal)
            if guidance is not None:
                v = v + guidance.correction(x, k * dt, scene, space)
            x = pin(space.expmap(x, dt * v), start, goal)
        if guidance is not None:
            x = pin(guidance.finish(x, dt, scene, space), start, goal)
        return x

"""DDPM (Ho et al. 2020) on the residual from the straight line, at matched network evaluations.

Work in units of the prior: y = (x - line(s, g)) / prior_std, endpoints 0. With the cosine
schedule (Nichol & Dhariwal 2021) over ``train_timesteps`` T,

    abar(k) = f(k) / f(0),  f(k) = cos^2( (k/T + c) / (1 + c) * pi/2 ),   k = 0..T  (abar(T) = 0)
    y_k = sqrt(abar_k) y_0 + sqrt(1 - abar_k) eps,      x_k = line + prior_std * y_k,

so x_T ~ prior(s, g), the same prior as flow matching. The field is trained on
v-prediction (Salimans & Ho 2022), target v = sqrt(abar) eps - sqrt(1 - abar) y_0, stable at
abar -> 0 where eps-prediction divides by sqrt(abar). It is a free vector like a velocity, so
an equivariant field predicts it equivariantly. The network's time input is tau = 1 - k/T
(0 at the prior, 1 at the data, as in flow matching).

Sampling is DDIM (Song et al. 2021) on the strided schedule k_j = round(T (steps - j)/steps),
j = 0..steps-1, then 0: exactly ``steps`` network evaluations, the same as FM's Euler steps.
eta = 0 is deterministic; eta = 1 the DDPM-ancestral variance. Endpoints are pinned.

``prior_modes = K`` makes eps the smooth bridge noise of ``prior.py`` instead of white noise,
in the forward process and in the ancestral noise alike (a Gaussian of another covariance:
every identity above holds unchanged).
"""
from __future__ import annotations

import math

import torch

from ..constants import N_WAYPOINTS
from .base import one_time
from .guidance import check_guidance
from .prior import (
    DEFAULT_PRIOR_STD,
    R3,
    check_prior_modes,
    check_prior_std,
    check_steps,
    check_temperature,
    interior_mask,
    pin,
    prior_noise,
    sample_prior,
    space_of,
    straight_line,
)


def _euclidean_only(field, space) -> None:
    space = space_of(field, space)
    if space != R3:
        raise ValueError(f"DDPM works on Euclidean3 (the point mass) only, not {space!r}: use FlowMatching")


class DDPM:
    def __init__(self, steps: int = 8, prior_std: float = DEFAULT_PRIOR_STD, train_timesteps: int = 1000,
                 cosine_offset: float = 0.008, eta: float = 0.0, prior_modes: int | None = None):
        self.steps = check_steps(steps)
        self.prior_std = check_prior_std(prior_std)
        self.prior_modes = check_prior_modes(prior_modes)
        self.T = check_steps(train_timesteps)
        if self.steps > self.T:
            raise ValueError(f"steps={steps} exceeds train_timesteps={train_timesteps}")
        if not 0 <= eta <= 1:
            raise ValueError(f"eta must lie in [0, 1], got {eta}")
        self.cosine_offset, self.eta = float(cosine_offset), float(eta)
        k = torch.arange(self.T + 1, dtype=torch.float64) / self.T
        f = torch.cos((k + self.cosine_offset) / (1 + self.cosine_offset) * math.pi / 2) ** 2
        abar = (f / f[0]).clamp(0, 1)
        abar[-1] = 0.0
        self.alpha_bar = abar                                         # (T + 1,) float64

    def __repr__(self) -> str:
        return (f"DDPM(steps={self.steps}, prior_std={self.prior_std}, train_timesteps={self.T}, "
                f"eta={self.eta}" + ("" if self.prior_modes is None else f", prior_modes={self.prior_modes}")
                + ")")

    def prior(self, start, goal, generator: torch.Generator | None = None,
              temperature: float = 1.0) -> torch.Tensor:
        return sample_prior(start, goal, self.prior_std * temperature, self.prior_modes, N_WAYPOINTS,
                            generator)

    def _abar(self, k: torch.Tensor, like: torch.Tensor) -> torch.Tensor:
        return self.alpha_bar.to(like.device)[k.to(like.device)].to(like.dtype)

    def sample_path(self, x0: torch.Tensor, x1: torch.Tensor, t: torch.Tensor):
        """Noise the data x1 to flow time t (tau = 1 - k/T) with the prior sample x0 as noise.

        x0 (B, N, 3) a prior sample (line + prior_std eps), x1 data, t (B,) in [0, 1]
        -> (x_k, v-target), both in world units / prior units respectively.
        """
        k = ((1 - t) * self.T).round().long().clamp(0, self.T)
        line = straight_line(x1[:, 0], x1[:, -1], x1.shape[1])
        eps = (x0 - line) / self.prior_std
        y0 = (x1 - line) / self.prior_std
        a = self._abar(k, x1)[:, None, None]
        y_k = a.sqrt() * y0 + (1 - a).sqrt() * eps
        return line + self.prior_std * y_k, a.sqrt() * eps - (1 - a).sqrt() * y0

    def loss(self, field, batch: dict, generator: torch.Generator | None = None, space=None) -> torch.Tensor:
        _euclidean_only(field, space)
        x1, s, g = batch["paths"], batch["start"], batch["goal"]
        B = x1.shape[0]
        k = torch.randint(1, self.T + 1, (B,), generator=generator).to(x1.device)
        t = 1 - k.to(x1.dtype) / self.T
        x_k, target = self.sample_path(self.prior(s, g, generator), x1, t)
        v = field(x_k, t, batch["scene"], s, g)
        w = interior_mask(x1.shape[1], x1.dtype, x1.device)
        return ((v - target) ** 2 * w).sum() / (w.sum() * B * 3)

    def schedule(self, steps: int) -> list[int]:
        """The strided timesteps k_0 = T > k_1 > ... > k_{steps-1} > k_steps = 0."""
        ks = [int(round(self.T * (steps - j) / steps)) for j in range(steps + 1)]
        if len(set(ks)) != len(ks):
            raise ValueError(f"steps={steps} is too many for train_timesteps={self.T}")
        return ks

    @torch.no_grad()
    def sample(self, field, scene, start, goal, steps: int | None = None,
               generator: torch.Generator | None = None, x0: torch.Tensor | None = None,
               guidance=None, space=None, temperature: float = 1.0) -> torch.Tensor:
        """DDIM from the prior with ``steps`` evaluations: (B, 64, 3), endpoints exact.

        x0 (B, 64, 3), optional: start from this prior sample instead of drawing one.
        temperature: the initial noise's std times this (1 = the trained prior).
        guidance: optional ``objectives.guidance.CostGuidance``; its correction at the current
        waypoints, times 1/steps, is added after every DDIM update (never the default)."""
        _euclidean_only(field, space)
        steps = self.steps if steps is None else check_steps(steps)
        guidance = check_guidance(guidance)
        ks = self.schedule(steps)
        temperature = check_temperature(temperature, given_x0=x0 is not None)
        x = self.prior(start, goal, generator, temperature) if x0 is None else pin(x0, start, goal)
        line = straight_line(start, goal, x.shape[1])
        w = interior_mask(x.shape[1], x.dtype, x.device)
        y = (x - line) / self.prior_std
        B = x.shape[0]
        for k, k_next in zip(ks[:-1], ks[1:]):
            a, a_next = float(self.alpha_bar[k]), float(self.alpha_bar[k_next])
            t = one_time(1 - k / self.T, B, x)
            v = field(line + self.prior_std * y, t, scene, start, goal)
            y0 = math.sqrt(a) * y - math.sqrt(1 - a) * v
            eps = math.sqrt(1 - a) * y + math.sqrt(a) * v
            sig = self.eta * math.sqrt(max((1 - a_next) / max(1 - a, 1e-300) * (1 - a / a_next), 0.0))
            if guidance is not None:
                corr = guidance.correction(line + self.prior_std * y, 1 - k / self.T, scene)
            y = math.sqrt(a_next) * y0 + math.sqrt(max(1 - a_next - sig ** 2, 0.0)) * eps
            if sig > 0:
                y = y + sig * prior_noise(B, y.shape[1], self.prior_modes, y.dtype, y.device, generator)
            if guidance is not None:
                y = y + corr / (steps * self.prior_std)
            y = y * w
        x = line + self.prior_std * y
        if guidance is not None:
            x = guidance.finish(x, 1.0 / steps, scene)
        return pin(x, start, goal)

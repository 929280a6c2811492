"""The prior both objectives start from: the straight line from s to g plus isotropic noise.

    x0_i = s + (i/(N-1)) (g - s) + prior_std * eps_i,  eps_i ~ N(0, I_3),  i = 1..N-2
    x0_0 = s,  x0_{N-1} = g  (pinned)

Equivariant under SE(3): T x0 has the law of the prior of T P (the line moves with its
endpoints and isotropic noise is rotation-invariant), so it is the same in every frame and the
planner inherits Eq. planner-equivariance from an equivariant field.

prior_std = 0.2 by default: on the order of the obstacles' size in [-1, 1]^3, so the samples
start spread across the homotopy classes around the line without leaving the box (the issue
suggests 0.1-0.3).
"""
from __future__ import annotations

import torch

from ..constants import N_WAYPOINTS

DEFAULT_PRIOR_STD = 0.2


def straight_line(start: torch.Tensor, goal: torch.Tensor, n: int = N_WAYPOINTS) -> torch.Tensor:
    """start, goal (B, 3) -> (B, n, 3) evenly spaced waypoints, endpoints exact."""
    tau = torch.linspace(0, 1, n, dtype=start.dtype, device=start.device)[None, :, None]
    line = (1 - tau) * start[:, None, :] + tau * goal[:, None, :]
    line[:, 0], line[:, -1] = start, goal
    return line


def interior_mask(n: int, dtype, device) -> torch.Tensor:
    """(1, n, 1): 0 at the two endpoints, 1 inside."""
    m = torch.ones(1, n, 1, dtype=dtype, device=device)
    m[:, 0] = 0
    m[:, -1] = 0
    return m


def pin(x: torch.Tensor, start: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
    """Set x[:, 0] = start and x[:, -1] = goal exactly (out of place)."""
    x = x.clone()
    x[:, 0], x[:, -1] = start, goal
    return x


def gaussian_prior(start: torch.Tensor, goal: torch.Tensor, prior_std: float,
                   n: int = N_WAYPOINTS, generator: torch.Generator | None = None) -> torch.Tensor:
    """Sample x0 (B, n, 3) as above."""
    line = straight_line(start, goal, n)
    eps = torch.randn(line.shape, generator=generator, dtype=line.dtype, device="cpu").to(line.device)
    return line + prior_std * eps * interior_mask(n, line.dtype, line.device)


def check_prior_std(prior_std: float) -> float:
    if not prior_std > 0:
        raise ValueError(f"prior_std must be > 0, got {prior_std}")
    return float(prior_std)


def check_steps(steps) -> int:
    if int(steps) != steps or int(steps) < 1:
        raise ValueError(f"steps must be a positive integer, got {steps}")
    return int(steps)

"""The prior both objectives start from: the geodesic from s to g plus isotropic noise.

    x0_i = s + (i/(N-1)) (g - s) + prior_std * eps_i,  eps_i ~ N(0, I_3),  i = 1..N-2
    x0_0 = s,  x0_{N-1} = g  (pinned)

on the point mass; on any state space (``lit_symplan.geometry.spaces``) the line is the
space's geodesic and the noise a tangent vector, x0_i = exp(geo_i, eps_i) with eps_i ~ N(0, I)
in the tangent space, its angular part (a pose's) scaled by ``rotation_std`` instead.

Equivariant under SE(3): T x0 has the law of the prior of T P (the line moves with its
endpoints and isotropic noise is rotation-invariant), so it is the same in every frame and the
planner inherits Eq. planner-equivariance from an equivariant field.

prior_std = 0.2 by default: on the order of the obstacles' size in [-1, 1]^3.

That white noise is the paper's prior, and it spreads almost nothing across homotopy classes:
projected on the path's slowest shape (one bump), 62 independent draws of std 0.2 give a
bump of std about 0.036, so the flow starts every sample near the line and must choose the
side of an obstacle from a tiny signal. ``bridge_prior`` is the smooth alternative (an
option, never the paper's cells' default): the first ``modes`` Karhunen-Loeve terms of a
Brownian bridge pinned at both ends,

    eps(tau) = c * sum_{k=1..modes} sqrt(2) sin(k pi tau) / (k pi) * z_k,   z_k ~ N(0, I_3),

scaled by c so that its largest marginal std (mid-path) is ``prior_std``. Each coordinate is an
independent draw from one law, so it is rotation-invariant like the white prior, and the
planner stays SE(3)-equivariant.

On poses the same series runs on all six tangent coordinates (v, omega) of the geodesic, the
angular block scaled to ``rotation_std`` at mid-path, and is pinned at both ends (eps_0 =
eps_{N-1} = 0). omega is the spatial angular velocity, so a motion T = (Q, tau) maps
exp_x(v, omega) to exp_{T x}(Q v, Q omega): with each 3-vector block isotropic, the prior of
T P is T applied to the prior of P in law, in every frame (``tests/rigid/test_body_recipe.py``).
"""
from __future__ import annotations

import functools
import math

import torch

from ..constants import MAX_STEPS, N_WAYPOINTS
from ..geometry.spaces import Euclidean3, StateSpace, pin

DEFAULT_PRIOR_STD = 0.2
DEFAULT_PRIOR_ROT_STD = 0.5      # radians, for spaces with an orientation
R3 = Euclidean3()


def straight_line(start: torch.Tensor, goal: torch.Tensor, n: int = N_WAYPOINTS) -> torch.Tensor:
    """start, goal (B, 3) -> (B, n, 3) evenly spaced waypoints, endpoints exact."""
    return R3.geodesic(start, goal, n)


def interior_mask(n: int, dtype, device) -> torch.Tensor:
    """(1, n, 1): 0 at the two endpoints, 1 inside."""
    m = torch.ones(1, n, 1, dtype=dtype, device=device)
    m[:, 0] = 0
    m[:, -1] = 0
    return m


def prior_noise(batch: int, n: int, modes: int | None, dtype=torch.float32, device=None,
                generator: torch.Generator | None = None, dims: int = 3) -> torch.Tensor:
    """Unit-scale prior noise (batch, n, dims), zero at both ends: white N(0, I) on the interior
    (modes None, the paper's) or the bridge series of ``modes`` terms (largest marginal std 1)."""
    z = prior_draws(batch, n, modes, dtype, generator, dims)
    if modes is None:
        return (z * interior_mask(n, dtype, "cpu")).to(device)
    return torch.einsum("nk,bkd->bnd", bridge_basis(n, modes, dtype), z).to(device)


def prior_draws(batch: int, n: int, modes: int | None, dtype=torch.float32,
                generator: torch.Generator | None = None, dims: int = 3) -> torch.Tensor:
    """The standard normal draws behind ``prior_noise`` (on the CPU, so a seed gives the same noise
    on every device): (batch, n, dims) white, or (batch, modes, dims) bridge coefficients."""
    return torch.randn((batch, n if modes is None else modes, dims), generator=generator, dtype=dtype,
                       device="cpu")


def sample_prior(start: torch.Tensor, goal: torch.Tensor, prior_std: float, modes: int | None = None,
                 n: int = N_WAYPOINTS, generator: torch.Generator | None = None, space: StateSpace = R3,
                 rotation_std: float = DEFAULT_PRIOR_ROT_STD) -> torch.Tensor:
    """x0 (B, n, dim) = exp(geodesic, scaled prior_noise), pinned: the one prior both objectives use."""
    line = space.geodesic(start, goal, n)
    eps = prior_noise(line.shape[0], n, modes, line.dtype, line.device, generator, space.tangent_dim)
    return pin(space.expmap(line, space.scale_tangent(eps, prior_std, rotation_std)), start, goal)


def gaussian_prior(start: torch.Tensor, goal: torch.Tensor, prior_std: float,
                   n: int = N_WAYPOINTS, generator: torch.Generator | None = None) -> torch.Tensor:
    """The paper's white-noise prior (module docstring)."""
    return sample_prior(start, goal, prior_std, None, n, generator)


def bridge_basis(n: int, modes: int, dtype=torch.float64, device=None) -> torch.Tensor:
    """(n, modes): column k is sqrt(2) sin(k pi tau) / (k pi) at tau = i / (n - 1), scaled so the
    largest row norm (the largest marginal std of the series) is 1; rows 0 and n-1 are 0."""
    return _bridge_basis64(int(n), int(modes)).to(dtype=dtype, device=device,
                                                  copy=True)  # callers may write to it


@functools.lru_cache(maxsize=16)
def _bridge_basis64(n: int, modes: int) -> torch.Tensor:
    """The float64 basis, built once per (n, modes): every training step and sampling call uses it."""
    tau = torch.linspace(0, 1, n, dtype=torch.float64)
    k = torch.arange(1, modes + 1, dtype=torch.float64)
    basis = 2 ** 0.5 * torch.sin(torch.pi * tau[:, None] * k[None, :]) / (torch.pi * k[None, :])
    basis[0], basis[-1] = 0.0, 0.0
    return basis / basis.norm(dim=1).max()


def bridge_prior(start: torch.Tensor, goal: torch.Tensor, prior_std: float, modes: int,
                 n: int = N_WAYPOINTS, generator: torch.Generator | None = None) -> torch.Tensor:
    """The smooth bridge prior (module docstring), pinned."""
    return sample_prior(start, goal, prior_std, modes, n, generator)


def space_of(field, space: StateSpace | None = None) -> StateSpace:
    """The state space an objective works on: ``space`` if given, else the field's (a plain
    function as a field, e.g. an oracle in a test, acts on R^3)."""
    return space if space is not None else getattr(field, "space", R3)


def check_prior_modes(modes) -> int | None:
    """None (white noise, the paper's prior) or a positive integer number of bridge modes."""
    if modes is None:
        return None
    if int(modes) != modes or int(modes) < 1:
        raise ValueError(f"prior_modes must be null (white noise) or a positive integer, got {modes}")
    return int(modes)


def check_prior_std(prior_std: float) -> float:
    if not prior_std > 0:
        raise ValueError(f"prior_std must be > 0, got {prior_std}")
    return float(prior_std)


def check_temperature(temperature, given_x0: bool = False) -> float:
    """The sampling temperature: a finite number > 0 (1 = the prior the model was trained on);
    with ``given_x0`` (the caller passed its own prior sample) only 1, which changes nothing."""
    if isinstance(temperature, bool) or not isinstance(temperature, (int, float)) \
            or not math.isfinite(temperature) or temperature <= 0:
        raise ValueError(f"temperature must be a finite number > 0 (1 = the trained prior), "
                         f"got {temperature!r}")
    if given_x0 and temperature != 1:
        raise ValueError(f"temperature {temperature:g} scales a drawn prior, but x0 was given: "
                         f"scale x0 instead")
    return float(temperature)


def check_steps(steps) -> int:
    """A positive integer number of steps, at most ``constants.MAX_STEPS``."""
    if int(steps) != steps or int(steps) < 1:
        raise ValueError(f"steps must be a positive integer, got {steps}")
    if int(steps) > MAX_STEPS:
        raise ValueError(f"steps must be <= {MAX_STEPS} (MAX_STEPS in lit_symplan/constants.py), got {steps}")
    return int(steps)

"""Frame averaging (paper Eq. frame-averaging) is an orthogonal projection onto C_K-equivariant fields."""
import functools
import math

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from lit_symplan.frames import FrameAveraging, Reduced, World, roll_average
from lit_symplan.frames.equivariance import random_task
from lit_symplan.models import (
    VelocityField,
    tiny_network,
)


@functools.lru_cache(maxsize=None)
def net(kind, seed=0):
    torch.manual_seed(seed)
    return tiny_network(Reduced(), equivariant=kind == "so2").double()


def frame_inputs(seed):
    task = random_task(torch.Generator().manual_seed(seed))
    x_f, scene_f, cond = Reduced().to_frame(task["x"], task["scene"], task["start"], task["goal"])
    return x_f, task["t"], scene_f, cond


@torch.no_grad()
def residual(h, inputs, k):
    """r = ||f - A f|| / ||A f|| (paper Eq. residual-def) on one batch."""
    f = h(*inputs)
    Af = roll_average(h, *inputs, k=k)
    return float((f - Af).norm() / Af.norm())


@pytest.mark.parametrize("k", [2, 5])
@settings(max_examples=6)
@given(seed=st.integers(0, 2**31 - 1))
def test_projection_is_idempotent(k, seed):
    """A(A f) = A f, while A f != f for a plain trunk (the negative control)."""
    h = net("plain")
    inputs = frame_inputs(seed)
    Af = roll_average(h, *inputs, k=k)
    AAf = roll_average(lambda *a: roll_average(h, *a, k=k), *inputs, k=k)
    assert (AAf - Af).abs().max() < 1e-10 * Af.abs().max()
    assert (h(*inputs) - Af).abs().max() > 1e-3 * Af.abs().max()


@pytest.mark.parametrize("kind,zero", [("so2", True), ("plain", False)])
@given(seed=st.integers(0, 2**31 - 1))
def test_residual_of_an_equivariant_field_is_zero(kind, zero, seed):
    r = residual(net(kind), frame_inputs(seed), k=8)
    assert (r < 1e-10) if zero else (r > 1e-3), r


def orbit(h, inputs, k):
    """F_j = R_1(theta_j)^T h(R_1(theta_j) x), j = 0..k-1: (k, B, N, 3)."""
    return torch.stack([roll_average(h, *inputs, k=1, offset=2 * math.pi * j / k) for j in range(k)])


@settings(max_examples=6)
@given(seed=st.integers(0, 2**31 - 1))
@torch.no_grad()
def test_symmetrisation_budget(seed):
    """Proposition 4 on the orbit: ||f - f*||^2 = ||A f - f*||^2 + ||f - A f||^2 for equivariant f*."""
    k = 6
    f, f_star = net("plain"), net("so2")
    inputs = frame_inputs(seed)
    F, F_star = orbit(f, inputs, k), orbit(f_star, inputs, k)
    assert (F_star - F_star[0]).abs().max() < 1e-10       # f* is equivariant: constant on the orbit
    Af = roll_average(f, *inputs, k=k)
    lhs = ((F - F_star) ** 2).sum()
    rhs = k * ((Af - F_star[0]) ** 2).sum() + ((F - Af) ** 2).sum()
    assert abs(float(lhs - rhs)) < 1e-10 * float(lhs)
    # negative control: a non-equivariant "f*" breaks the identity
    G = orbit(net("plain", seed=1), inputs, k) * 0.5 + 0.1
    lhs_bad = ((F - G) ** 2).sum()
    rhs_bad = k * ((Af - G[0]) ** 2).sum() + ((F - Af) ** 2).sum()
    assert abs(float(lhs_bad - rhs_bad)) > 1e-6 * float(lhs_bad)


def test_frame_averaging_needs_the_reduced_frame():
    with pytest.raises(ValueError, match="Reduced"):
        FrameAveraging(World())
    with pytest.raises(ValueError, match="k >= 1"):
        FrameAveraging(Reduced(), k=0)


def test_inference_only_wrapping_shares_the_weights():
    h = net("plain")
    f = VelocityField(Reduced(), h)
    fa = VelocityField(FrameAveraging(f.frame, k=4), f.network)
    assert fa.network is f.network
    task = random_task(torch.Generator().manual_seed(0))
    args = (task["x"], task["t"], task["scene"], task["start"], task["goal"])
    x_f, scene_f, cond = Reduced().to_frame(task["x"], task["scene"], task["start"], task["goal"])
    ref = Reduced().from_frame(roll_average(h, x_f, task["t"], scene_f, cond, k=4), task["start"],
                               task["goal"])
    assert torch.allclose(fa(*args), ref, atol=1e-12)

"""Eq. planner-equivariance end to end: an equivariant field and a moved prior sample give the
moved trajectory, sample(T P, T x0) = T sample(P, x0), for both objectives; a field that is
not equivariant (plain trunk in the reduced frame) does not."""
import functools

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from lit_symplan.frames import Reduced, random_task, transform_task
from lit_symplan.geometry.se3 import apply_points, random_rigid_motion
from lit_symplan.models import (
    VelocityField,
    tiny_network,
)
from lit_symplan.objectives import DDPM, FlowMatching


@functools.lru_cache(maxsize=None)
def field(kind):
    torch.manual_seed(0)
    return VelocityField(Reduced(), tiny_network(Reduced(), equivariant=kind == "so2")).double()


@pytest.mark.parametrize("objective", [FlowMatching(steps=4), DDPM(steps=4)], ids=["fm", "ddpm"])
@pytest.mark.parametrize("kind,equivariant", [("so2", True), ("plain", False)])
@settings(max_examples=6)
@given(seed=st.integers(0, 2**31 - 1))
def test_sampler_is_equivariant(objective, kind, equivariant, seed):
    g = torch.Generator().manual_seed(seed)
    task = random_task(g, batch=2)
    Q, tau = random_rigid_motion(g, (2,))
    moved = transform_task(task, Q, tau)
    x0 = objective.prior(task["start"], task["goal"], g)
    x = objective.sample(field(kind), task["scene"], task["start"], task["goal"], x0=x0)
    x_T = objective.sample(field(kind), moved["scene"], moved["start"], moved["goal"],
                           x0=apply_points(Q, tau, x0))
    assert torch.equal(x_T[:, 0], moved["start"]) and torch.equal(x_T[:, -1], moved["goal"])
    err = float((x_T - apply_points(Q, tau, x)).abs().max())
    assert (err < 1e-9) if equivariant else (err > 1e-3), err

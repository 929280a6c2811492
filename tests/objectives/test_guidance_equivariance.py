"""The guided sampler stays equivariant: the SDF moves with the scene, so its gradient turns with
it, and sample(T P, T x0; guidance) = T sample(P, x0; guidance) for an equivariant field, both
objectives. Negative control: a cost that reads a world coordinate (the height z) breaks it."""
import functools

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from lit_symplan.frames import Reduced, random_task, transform_task
from lit_symplan.geometry.se3 import apply_points, random_rigid_motion
from lit_symplan.models import SO2EquivariantTCN, SO2PointNetEncoder, VelocityField
from lit_symplan.objectives import DDPM, FlowMatching
from lit_symplan.objectives.guidance import CollisionGuidance, CostGuidance, collision_hinge


@functools.lru_cache(maxsize=None)
def so2_field():
    torch.manual_seed(0)
    net = SO2EquivariantTCN(channels=16, n_blocks=2, dilations=(1, 2), cond_dim=1, time_dim=16,
                            encoder=SO2PointNetEncoder(16, 16, 2))
    return VelocityField(Reduced(), net).double()


def hinge_plus_height(x, scene):
    """Not invariant: the hinge plus the waypoints' world height."""
    return collision_hinge(x, scene, margin=0.5) + 0.5 * x[..., 2].sum(-1)


GUIDANCES = {
    "sdf": (CollisionGuidance(weight=0.5, margin=0.5, final_steps=2), True),      # margin 0.5: always active
    "sdf-autograd": (CollisionGuidance(weight=0.5, margin=0.5, final_steps=2, compiled=False), True),
    "sdf-raw-gradient": (CollisionGuidance(weight=0.5, margin=0.5, final_steps=2, smoothing=0.0), True),
    "sdf-clipped": (CollisionGuidance(weight=0.5, margin=0.5, final_steps=2, clip=0.05), True),
    "height": (CostGuidance(hinge_plus_height, weight=0.5, final_steps=2), False),
    "height-smoothed": (CostGuidance(hinge_plus_height, weight=0.5, final_steps=2, smoothing=4.0), False),
    "height-clipped": (CostGuidance(hinge_plus_height, weight=0.5, final_steps=2, clip=0.05), False),
}


@pytest.mark.parametrize("objective", [FlowMatching(steps=4), DDPM(steps=4)], ids=["fm", "ddpm"])
@pytest.mark.parametrize("cost", list(GUIDANCES))
@settings(max_examples=5)
@given(seed=st.integers(0, 2**31 - 1))
def test_guided_sampler_is_equivariant(objective, cost, seed):
    guidance, equivariant = GUIDANCES[cost]
    g = torch.Generator().manual_seed(seed)
    task = random_task(g, batch=2)
    Q, tau = random_rigid_motion(g, (2,))
    moved = transform_task(task, Q, tau)
    x0 = objective.prior(task["start"], task["goal"], g)
    f = so2_field()
    x = objective.sample(f, task["scene"], task["start"], task["goal"], x0=x0, guidance=guidance)
    x_T = objective.sample(f, moved["scene"], moved["start"], moved["goal"], x0=apply_points(Q, tau, x0),
                           guidance=guidance)
    unguided = objective.sample(f, task["scene"], task["start"], task["goal"], x0=x0)
    assert float((x - unguided).abs().max()) > 1e-2          # the guidance did act
    assert torch.equal(x_T[:, 0], moved["start"]) and torch.equal(x_T[:, -1], moved["goal"])
    err = float((x_T - apply_points(Q, tau, x)).abs().max())
    assert (err < 1e-9) if equivariant else (err > 1e-3), err

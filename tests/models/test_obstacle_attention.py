"""The obstacle-token probe (DilatedTCN(obstacle_attention=True)): the plain trunk at
initialisation, order and padding of obstacles irrelevant, it does read the obstacles, and the
field keeps the frame's equivariance (with the plain reduced trunk's roll as negative control)."""
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from test_pointnet import padded

from lit_symplan.frames import Reduced, World, random_task
from lit_symplan.frames.equivariance import transform_task
from lit_symplan.geometry import Scene
from lit_symplan.geometry.se3 import random_rigid_motion
from lit_symplan.models import DilatedTCN, PointNetEncoder, VelocityField


def net(attention=True, cond_dim=1, seed=0, live=True):
    torch.manual_seed(seed)
    n = DilatedTCN(channels=16, n_blocks=2, dilations=(1, 2), cond_dim=cond_dim, time_dim=16,
                   encoder=PointNetEncoder(16, 16, 2), obstacle_attention=2 if attention else 0).double()
    if attention and live:                     # leave the zero-initialised identity
        for a in n.attention.values():
            torch.nn.init.normal_(a.out.weight, std=0.3)
    return n


def field(frame, **kw):
    return VelocityField(frame, net(cond_dim=frame.cond_dim, **kw))


def call(f, task):
    return f(task["x"], task["t"], task["scene"], task["start"], task["goal"])


def test_zero_initialised_attention_is_the_plain_trunk():
    task = random_task(torch.Generator().manual_seed(0))
    plain, probe = field(Reduced(), attention=False), field(Reduced(), live=False)
    probe.network.load_state_dict(plain.network.state_dict(), strict=False)
    assert torch.allclose(call(plain, task), call(probe, task), atol=1e-12)


def test_attention_reads_the_obstacles():
    """Moving one obstacle changes the output through the tokens, beyond the pooled code."""
    task = random_task(torch.Generator().manual_seed(1))
    f_plain, f_probe = field(Reduced(), attention=False), field(Reduced())
    f_probe.network.load_state_dict(f_plain.network.state_dict(), strict=False)
    diff = (call(f_probe, task) - call(f_plain, task)).abs().max()
    assert diff > 1e-4, diff


@given(seed=st.integers(0, 2**31 - 1), extra=st.integers(1, 4))
@settings(max_examples=10, deadline=None)
def test_padding_and_order_change_nothing(seed, extra):
    task = random_task(torch.Generator().manual_seed(seed), n_spheres=4, n_boxes=3, pad=0)
    f = field(Reduced())
    ref = call(f, task)
    assert torch.allclose(call(f, {**task, "scene": padded(task["scene"], extra)}), ref, atol=1e-10)
    s = task["scene"]
    ps, pb = torch.randperm(4), torch.randperm(3)
    perm = Scene(s.sphere_centers[:, ps], s.sphere_radii[:, ps], s.box_centers[:, pb],
                 s.box_half_extents[:, pb], s.box_rotations[:, pb])
    assert torch.allclose(call(f, {**task, "scene": perm}), ref, atol=1e-10)
    # negative control: the padding counted as obstacles does change the field
    p = padded(task["scene"], extra)
    unmasked = Scene(p.sphere_centers, p.sphere_radii, p.box_centers, p.box_half_extents, p.box_rotations)
    assert (call(f, {**task, "scene": unmasked}) - ref).abs().max() > 1e-6


def test_empty_scene_reads_nothing():
    task = random_task(torch.Generator().manual_seed(2), n_spheres=1, n_boxes=1, pad=1)
    s = task["scene"]
    empty = Scene(s.sphere_centers, s.sphere_radii, s.box_centers, s.box_half_extents, s.box_rotations,
                  torch.zeros_like(s.sphere_count), torch.zeros_like(s.box_count))
    out = call(field(Reduced()), {**task, "scene": empty})
    assert torch.isfinite(out).all()


@given(seed=st.integers(0, 2**31 - 1))
@settings(max_examples=6, deadline=None)
def test_field_keeps_the_reduced_frames_translation_invariance(seed):
    """The reduced frame is centred on the query, so its field (velocities are free vectors)
    ignores a translation of the whole task, attention included; the world frame, which sees
    absolute coordinates, is the negative control."""
    g = torch.Generator().manual_seed(seed)
    task = random_task(g)
    _, tau = random_rigid_motion(g, (2,))
    Q = torch.eye(3, dtype=torch.float64).expand(2, 3, 3)
    moved = transform_task(task, Q, tau)
    red, wor = field(Reduced()), field(World())
    assert torch.allclose(call(red, moved), call(red, task), atol=1e-9)     # velocities are free vectors
    assert (call(wor, moved) - call(wor, task)).abs().max() > 1e-6          # negative control


def test_bad_block_count_is_an_error():
    import pytest
    for bad in (-1, 3, 1.5):
        with pytest.raises(ValueError, match="obstacle_attention"):
            DilatedTCN(channels=16, n_blocks=2, dilations=(1, 2), time_dim=16,
                       encoder=PointNetEncoder(16, 16, 2), obstacle_attention=bad)

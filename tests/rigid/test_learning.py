"""Learning on SE(3): frames on SE3Poses (Proposition 1 for poses), equivariance of the untrained
pose pipeline with negative controls, flow matching on R^3 x SO(3). Everything goes through the
generic types (Frame, FrameAveraging, VelocityField, FlowMatching) with the state space SE3Poses."""
import math

import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

from lit_symplan.frames import FrameAveraging, Reduced, Translation, World
from lit_symplan.frames.equivariance import equivariance_error, motion_with_roll, random_task, transform_task
from lit_symplan.geometry import SE3Poses, query_frame, roll
from lit_symplan.geometry.se3 import random_rigid_motion
from lit_symplan.geometry.so3 import quat_angle, quat_log, quat_mul
from lit_symplan.geometry.spaces import turn
from lit_symplan.models import DilatedTCN, PointNetEncoder, VelocityField
from lit_symplan.objectives import FlowMatching

SE3 = SE3Poses()
BROKEN = 1e-3
seeds = st.integers(0, 2**31 - 1)


def pose_task(seed, dtype=torch.float64, B=2):
    g = torch.Generator().manual_seed(seed)
    task = random_task(g, batch=B, dtype=dtype, space=SE3)
    Q, tau = random_rigid_motion(g, (B,), dtype=dtype)
    return task, Q, tau


def field(frame, dtype=torch.float64, local_geometry=False):
    """An untrained tiny pose field; ``local_geometry`` reads [d, grad d] at the five spheres."""
    torch.manual_seed(0)
    enc = PointNetEncoder(hidden=16, out_dim=16, n_layers=2, query_dim=frame.obstacle_query_dim)
    net = DilatedTCN(channels=16, n_blocks=2, dilations=(1, 2), cond_dim=frame.cond_dim, time_dim=16,
                     encoder=enc, local_geometry=local_geometry, space=SE3,
                     state_features=9, velocity_dim=6)
    return VelocityField(frame, net).to(dtype)


def pose_equivariance_error(f, task, Q, tau):
    """max |f(T x, t, T P) - (Q v, Q omega)| / max |f(x, t, P)|, T acting through SE3Poses."""
    assert f.space == SE3
    return equivariance_error(f, task, Q, tau)


# ------------------------------------------------------------------ Proposition 1 for poses
@given(seed=seeds)
def test_reduced_pose_frame_canonical_endpoints_and_residual_roll(seed):
    task, Q, tau = pose_task(seed)
    fr = Reduced(space=SE3)
    feats, _, cond = fr.to_frame(task["x"], task["scene"], task["start"], task["goal"])
    R = fr.rotation(task["start"], task["goal"])
    l = (task["goal"][:, :3] - task["start"][:, :3]).norm(dim=-1)
    zero = torch.zeros_like(l)
    assert torch.allclose(feats[:, 0, :3], torch.stack([-l / 2, zero, zero], -1), atol=1e-12)
    assert torch.allclose(feats[:, -1, :3], torch.stack([l / 2, zero, zero], -1), atol=1e-12)
    # the moved task's frame differs from the original's by one roll R_1(theta), for positions
    # and orientations alike (the same theta)
    m = transform_task(task, Q, tau, SE3)
    feats2, _, cond2 = fr.to_frame(m["x"], m["scene"], m["start"], m["goal"])
    R2 = fr.rotation(m["start"], m["goal"])
    A = R2 @ Q @ R.transpose(1, 2)
    theta = torch.atan2(A[:, 2, 1], A[:, 1, 1])
    assert torch.allclose(A, roll(theta), atol=1e-9)
    assert torch.allclose(feats2, turn(roll(theta), feats), atol=1e-9)
    assert torch.allclose(cond2.query[:, 1:], turn(roll(theta), cond.query[:, 1:]), atol=1e-9)
    # negative control: the world pose frame keeps world coordinates (endpoints not canonical)
    fw, *_ = World(space=SE3).to_frame(task["x"], task["scene"], task["start"], task["goal"])
    assert (fw[:, 0, :3] - torch.stack([-l / 2, zero, zero], -1)).abs().max() > BROKEN


def test_frame_rotation_is_the_query_frame_on_poses():
    task, _, _ = pose_task(3)
    R = Reduced(space=SE3).rotation(task["start"], task["goal"])
    R0, _, _ = query_frame(task["start"][:, :3], task["goal"][:, :3])
    assert torch.allclose(R, R0, atol=1e-12)
    eye = torch.eye(3, dtype=R.dtype).expand_as(R)
    assert torch.equal(World(space=SE3).rotation(task["start"], task["goal"]), eye)


# ------------------------------------------------------------------ equivariance of the pipeline
CASES = [(World, False, False), (Translation, True, False), (Reduced, True, True)]


@pytest.mark.parametrize("dtype", [torch.float64, torch.float32])
@pytest.mark.parametrize("local_geometry", [False, True])
@pytest.mark.parametrize("frame_cls,trans_eq,zero_roll_eq", CASES)
@given(seed=seeds)
def test_translation(frame_cls, trans_eq, zero_roll_eq, local_geometry, dtype, seed, tol):
    f = field(frame_cls(space=SE3), dtype, local_geometry)
    task, _, tau = pose_task(seed, dtype)
    Q = torch.eye(3, dtype=dtype).expand(2, 3, 3)
    err = pose_equivariance_error(f, task, Q, tau)
    assert (err < tol[dtype]) if trans_eq else (err > BROKEN), err


@pytest.mark.parametrize("local_geometry", [False, True])
@pytest.mark.parametrize("frame_cls,trans_eq,zero_roll_eq", CASES)
@given(seed=seeds)
def test_rigid_motion_with_zero_residual_roll(frame_cls, trans_eq, zero_roll_eq, local_geometry, seed, tol):
    """SE(3) motions whose residual roll is 0: the reduced pose field is exactly equivariant,
    with the body's local geometry too (read at the sphere centres in the frame)."""
    f = field(frame_cls(space=SE3), local_geometry=local_geometry)
    task, Q0, tau0 = pose_task(seed)
    Q, tau = motion_with_roll(task["start"][:, :3], task["goal"][:, :3], Q0, tau0,
                              torch.zeros(2, dtype=torch.float64))
    err = pose_equivariance_error(f, task, Q, tau)
    assert (err < tol[torch.float64]) if zero_roll_eq else (err > BROKEN), err


@pytest.mark.parametrize("local_geometry", [False, True])
@given(seed=seeds)
def test_reduced_is_not_equivariant_to_a_nonzero_roll(local_geometry, seed):
    """Negative control: the residual SO(2) is not removed by the reduction alone."""
    f = field(Reduced(space=SE3), local_geometry=local_geometry)
    task, Q0, tau0 = pose_task(seed)
    Q, tau = motion_with_roll(task["start"][:, :3], task["goal"][:, :3], Q0, tau0,
                              torch.full((2,), 0.7, dtype=torch.float64))
    assert pose_equivariance_error(f, task, Q, tau) > BROKEN


@pytest.mark.parametrize("local_geometry", [False, True])
@pytest.mark.parametrize("k", [1, 4])
@given(seed=seeds, j=st.integers(0, 7))
def test_frame_averaging_at_and_off_its_rolls(k, local_geometry, seed, j, tol):
    f = field(FrameAveraging(Reduced(space=SE3), k=k), local_geometry=local_geometry)
    task, Q0, tau0 = pose_task(seed)
    th = torch.full((2,), 2 * math.pi * (j % k) / k, dtype=torch.float64)
    Q, tau = motion_with_roll(task["start"][:, :3], task["goal"][:, :3], Q0, tau0, th)
    assert pose_equivariance_error(f, task, Q, tau) < tol[torch.float64]
    if k > 1:                                            # negative control: half-way between rolls
        Q, tau = motion_with_roll(task["start"][:, :3], task["goal"][:, :3], Q0, tau0, th + math.pi / k)
        assert pose_equivariance_error(f, task, Q, tau) > BROKEN


def test_frame_averaging_k1_is_the_plain_field():
    task, _, _ = pose_task(5)
    a = field(Reduced(space=SE3))
    b = VelocityField(FrameAveraging(Reduced(space=SE3), k=1), a.network)
    args = (task["x"], task["t"], task["scene"], task["start"], task["goal"])
    assert torch.allclose(a(*args), b(*args), atol=1e-12)
    with pytest.raises(ValueError, match="Reduced"):
        FrameAveraging(World(space=SE3))


def test_field_checks_inputs():
    f = field(Reduced(space=SE3))
    task, _, _ = pose_task(1)
    with pytest.raises(ValueError, match=r"\(B, N, 7\)"):
        f(task["x"][..., :3], task["t"], task["scene"], task["start"], task["goal"])
    with pytest.raises(ValueError, match="start/goal"):
        f(task["x"], task["t"], task["scene"], task["start"][:, :3], task["goal"])
    with pytest.raises(ValueError, match="cond_dim"):
        VelocityField(World(space=SE3), field(Reduced(space=SE3)).network)
    with pytest.raises(ValueError, match="state_features"):       # a point-mass network on poses
        VelocityField(Reduced(space=SE3), field(Reduced()).network)


# ------------------------------------------------------------------ the objective
@given(seed=seeds)
def test_conditional_path_is_geodesic_with_its_target(seed):
    g = torch.Generator().manual_seed(seed)
    task, _, _ = pose_task(seed)
    fm = FlowMatching()
    x0 = fm.prior(task["start"], task["goal"], g, SE3)
    x1 = task["x"]
    x1[:, 0], x1[:, -1] = task["start"], task["goal"]
    for t0 in (0.0, 1.0):
        xt, _ = fm.sample_path(x0, x1, torch.full((2,), t0, dtype=torch.float64), SE3)
        ref = x0 if t0 == 0 else x1
        assert torch.allclose(xt[..., :3], ref[..., :3], atol=1e-12)
        assert quat_angle(xt[..., 3:], ref[..., 3:]).max() < 1e-6
    # finite difference of the path equals the target (spatial angular velocity)
    t, h = torch.full((2,), 0.4, dtype=torch.float64), 1e-6
    xa, u = fm.sample_path(x0, x1, t, SE3)
    xb, _ = fm.sample_path(x0, x1, t + h, SE3)
    assert torch.allclose((xb[..., :3] - xa[..., :3]) / h, u[..., :3], atol=1e-5)
    w_fd = quat_log(quat_mul(xb[..., 3:],
                             xa[..., 3:] * torch.tensor([1.0, -1, -1, -1], dtype=torch.float64))) / h
    assert torch.allclose(w_fd, u[..., 3:], atol=1e-4)
    # endpoints carry no target
    assert u[:, [0, -1]].abs().max() < 1e-9


@given(seed=seeds)
def test_sampling_keeps_unit_quaternions_and_exact_endpoints(seed):
    """Even a field with huge angular velocities leaves every rotation on SO(3)."""
    task, _, _ = pose_task(seed)
    fm = FlowMatching(steps=8)

    def wild(x, t, scene, s, g):
        return 50.0 * torch.randn(*x.shape[:-1], 6, dtype=x.dtype, generator=torch.Generator().manual_seed(1))
    y = fm.sample(wild, task["scene"], task["start"], task["goal"],
                  generator=torch.Generator().manual_seed(seed),
                  space=SE3)
    assert ((y[..., 3:].norm(dim=-1) - 1).abs().max() < 1e-12)
    assert torch.equal(y[:, 0], task["start"]) and torch.equal(y[:, -1], task["goal"])
    f = field(Reduced(space=SE3))
    y = fm.sample(f, task["scene"], task["start"], task["goal"],
                  generator=torch.Generator().manual_seed(seed))
    assert ((y[..., 3:].norm(dim=-1) - 1).abs().max() < 1e-12)


def test_loss_is_zero_for_the_exact_conditional_field_and_trains():
    task, _, _ = pose_task(2)
    fm = FlowMatching()
    f = field(Reduced(space=SE3))
    batch = dict(paths=SE3.geodesic(task["start"], task["goal"], 64), start=task["start"], goal=task["goal"],
                 scene=task["scene"])
    loss = fm.loss(f, batch, torch.Generator().manual_seed(0))
    loss.backward()
    assert loss > 0 and all(p.grad is not None for p in f.network.parameters() if p.requires_grad)
    # the prior's own noise is the target: a field returning it gives zero loss
    g = torch.Generator().manual_seed(0)
    x0 = fm.prior(task["start"], task["goal"], g, SE3)
    t = torch.rand(2, generator=g, dtype=torch.float64)
    _, target = fm.sample_path(x0, batch["paths"], t, SE3)
    exact = lambda *a: target
    assert float(fm.loss(exact, batch, torch.Generator().manual_seed(0), space=SE3)) < 1e-20


def test_prior_is_unit_and_pinned_and_rejects_bad_std():
    task, _, _ = pose_task(4)
    x0 = FlowMatching().prior(task["start"], task["goal"], torch.Generator().manual_seed(0), SE3)
    assert ((x0[..., 3:].norm(dim=-1) - 1).abs().max() < 1e-12)
    assert torch.equal(x0[:, 0], task["start"])
    with pytest.raises(ValueError):
        FlowMatching(prior_rot_std=0.0)

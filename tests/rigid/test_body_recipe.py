"""The calibrated L body and the recipe on poses: the body's floor (with the uncalibrated body as
the control), the local geometry read at its five spheres in the frame, the bridge prior on the
tangent coordinates, and the sampler's equivariance with local geometry (world as the control)."""
import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from lit_symplan.benchmark import make_scene
from lit_symplan.benchmark.rigid_problems import rigid_heldout_problems
from lit_symplan.frames import Reduced, World
from lit_symplan.frames.equivariance import motion_with_roll, random_task, transform_task
from lit_symplan.geometry import Euclidean3, SE3Poses
from lit_symplan.geometry.body import L_BODY_OFFSETS, l_body_offsets, sphere_centers
from lit_symplan.geometry.pose_collision import pose_clearance
from lit_symplan.geometry.sdf import sdf_and_grad_values
from lit_symplan.geometry.se3 import quat_to_matrix, random_rigid_motion, random_rotation
from lit_symplan.geometry.so3 import quat_angle
from lit_symplan.geometry.spaces import geodesic_trajectory
from lit_symplan.models import DilatedTCN, PointNetEncoder, VelocityField
from lit_symplan.models.local_geometry import local_geometry_dim, local_geometry_features
from lit_symplan.objectives import FlowMatching
from lit_symplan.objectives.prior import bridge_basis, sample_prior

SE3 = SE3Poses()
BROKEN = 1e-3
PAPER_FLOOR, BAND = 4.8, 0.5


def geodesic_floor(offsets) -> float:
    """% of the 500 rigid held-out problems (drawn for this body) whose geodesic is free."""
    probs = rigid_heldout_problems(offsets=offsets)
    free = [pose_clearance(geodesic_trajectory(p.start, p.goal), make_scene(p.env_index),
                           offsets=offsets) >= 0 for p in probs]
    return 100.0 * float(np.mean(free))


# ------------------------------------------------------------------------------- the body
@pytest.mark.slow
def test_the_calibrated_body_has_the_papers_floor_and_the_old_one_does_not():
    assert len(L_BODY_OFFSETS) == 5
    assert abs(geodesic_floor(L_BODY_OFFSETS) - PAPER_FLOOR) <= BAND
    old = l_body_offsets(0.15, 0.05)                     # the body before calibration (floor 9.8)
    assert abs(geodesic_floor(old) - PAPER_FLOOR) > BAND


def test_l_body_offsets_are_centred_and_bad_arms_are_named():
    off = l_body_offsets(0.3, 0.1)
    assert off.shape == (5, 3) and np.allclose(off.mean(0), 0)
    assert np.isclose(np.linalg.norm(off[3] - off[0]), 0.3)
    assert np.isclose(np.linalg.norm(off[4] - off[0]), 0.1)
    for bad in ((0.1, 0.1), (0.0, 0.1), (0.2, -0.1)):
        with pytest.raises(ValueError, match="arm lengths"):
            l_body_offsets(*bad)


def test_problems_depend_on_the_body():
    """Both ends free for the body asked for: a larger L rejects poses a smaller one keeps."""
    small = rigid_heldout_problems(envs=[250], pairs=5, offsets=l_body_offsets(0.15, 0.05))
    big = rigid_heldout_problems(envs=[250], pairs=5)
    assert not np.allclose(small[0].start, big[0].start)


# ------------------------------------------------------------------------------- local geometry
@pytest.mark.parametrize("frame_cls", [World, Reduced])
def test_geometry_points_are_the_sphere_centres_in_the_frame(frame_cls):
    task = random_task(torch.Generator().manual_seed(0), space=SE3)
    fr = frame_cls(space=SE3)
    x_f, _, _ = fr.to_frame(task["x"], task["scene"], task["start"], task["goal"])
    pts = SE3.geometry_points(x_f)                                             # (B, 64, 5, 3)
    world = sphere_centers(task["x"][..., :3], quat_to_matrix(task["x"][..., 3:]))
    want, _, _ = fr.points_to_frame(world.flatten(1, 2), task["scene"], task["start"][:, :3],
                                    task["goal"][:, :3])
    assert pts.shape == (2, 64, 5, 3)
    assert torch.allclose(pts, want.reshape(pts.shape), atol=1e-12)
    # negative control: the reference point alone (what the point mass reads) is not the body
    assert (Euclidean3().geometry_points(x_f[..., :3]) - pts).abs().max() > BROKEN


def test_body_local_geometry_reads_each_sphere_and_the_point_mass_is_unchanged():
    task = random_task(torch.Generator().manual_seed(1), space=SE3)
    x_f, scene_f, _ = Reduced(space=SE3).to_frame(task["x"], task["scene"], task["start"], task["goal"])
    lg = local_geometry_features(x_f, scene_f, SE3)
    assert lg.shape == (2, 64, 20) == (2, 64, local_geometry_dim(SE3))
    d, g = sdf_and_grad_values(SE3.geometry_points(x_f), scene_f)             # (B, N, 5), (B, N, 5, 3)
    blocks = lg.unflatten(-1, (5, 4))
    assert torch.allclose(blocks[..., 0], d.clamp(-1, 1)) and torch.equal(blocks[..., 1:], g)
    assert (blocks[..., 0, 0] - blocks[..., 3, 0]).abs().max() > BROKEN       # the spheres differ
    # the point mass: one point per waypoint, [d, grad d] as before
    p = task["x"][..., :3]
    d1, g1 = sdf_and_grad_values(p, task["scene"])
    want = torch.cat([d1.clamp(-1, 1)[..., None], g1], -1)
    assert torch.equal(local_geometry_features(p, task["scene"]), want)


def test_network_refuses_a_space_that_does_not_match_its_features():
    with pytest.raises(ValueError, match="state_features=3"):
        DilatedTCN(channels=16, n_blocks=1, local_geometry=True, space=SE3, state_features=3)
    with pytest.raises(ValueError, match="StateSpace"):
        DilatedTCN(channels=16, n_blocks=1, space="se3")
    with pytest.raises(ValueError, match="needs the state space"):
        DilatedTCN(channels=16, n_blocks=1, local_geometry=True, state_features=9, velocity_dim=6)
    DilatedTCN(channels=16, n_blocks=1, state_features=9, velocity_dim=6)    # a stored pre-link config


# ------------------------------------------------------------------------------- the bridge on poses
def _tangent_noise(x0, start, goal):
    """logmap(geodesic, x0): the prior's tangent noise (B, 64, 6)."""
    return SE3.logmap(SE3.geodesic(start, goal, 64), x0)


def _ends(B, seed=0):
    task = random_task(torch.Generator().manual_seed(seed), batch=1, space=SE3)
    return task["start"].expand(B, 7).clone(), task["goal"].expand(B, 7).clone()


def test_pose_bridge_is_pinned_smooth_and_scaled_per_part():
    s, g = _ends(4000)
    x0 = sample_prior(s, g, 0.2, 8, generator=torch.Generator().manual_seed(0), space=SE3, rotation_std=0.5)
    assert torch.equal(x0[:, 0], s) and torch.equal(x0[:, -1], g)
    assert torch.allclose(x0[..., 3:].norm(dim=-1), torch.ones(()).double(), atol=1e-12)
    eps = _tangent_noise(x0, s, g)
    proj = (lambda b: b @ torch.linalg.pinv(b))(bridge_basis(64, 8, torch.float64))
    assert torch.allclose(torch.einsum("mn,bnd->bmd", proj, eps), eps, atol=1e-9)   # in the 8-mode span
    std = eps.std(0)                                                                # (64, 6)
    assert abs(float(std[:, :3].max()) - 0.2) < 0.015 and abs(float(std[:, 3:].max()) - 0.5) < 0.04
    # negative control: white noise is not in the span
    w = _tangent_noise(sample_prior(s[:8], g[:8], 0.2, None, space=SE3), s[:8], g[:8])
    assert not torch.allclose(torch.einsum("mn,bnd->bmd", proj, w), w, atol=1e-3)


def test_pose_bridge_law_is_invariant_under_the_group_action():
    """The moved query's prior has the law of the moved prior: its tangent noise, turned back
    by Q^T, has the covariance of the original's (isotropic in v and in omega); a control with
    noise stretched along one axis changes under the same rotation."""
    s, g = _ends(20000, seed=2)
    Q = random_rotation(torch.Generator().manual_seed(4), dtype=torch.float64)
    Qb, tau = Q.expand(len(s), 3, 3), torch.tensor([0.1, -0.2, 0.05], dtype=torch.float64).expand(len(s), 3)
    sT, gT = SE3.act(Qb, tau, s), SE3.act(Qb, tau, g)
    gen = torch.Generator().manual_seed(3)
    eps = _tangent_noise(sample_prior(s, g, 0.2, 8, generator=gen, space=SE3), s, g)[:, 32]
    epsT = _tangent_noise(sample_prior(sT, gT, 0.2, 8, generator=gen, space=SE3), sT, gT)[:, 32]
    back = torch.cat([epsT[:, :3] @ Q, epsT[:, 3:] @ Q], -1)                 # Q^T on each 3-vector
    assert torch.allclose(torch.cov(eps.T), torch.cov(back.T), atol=0.006)
    stretched = eps * torch.tensor([2.0, 1, 1, 1, 1, 1], dtype=torch.float64)
    turned = torch.cat([stretched[:, :3] @ Q.T, stretched[:, 3:] @ Q.T], -1)
    assert not torch.allclose(torch.cov(stretched.T), torch.cov(turned.T), atol=0.006)


# ------------------------------------------------------------------------------- the sampler
def local_field(frame):
    torch.manual_seed(0)
    enc = PointNetEncoder(hidden=16, out_dim=16, n_layers=2)
    net = DilatedTCN(channels=16, n_blocks=2, dilations=(1, 2), cond_dim=frame.cond_dim, time_dim=16,
                     encoder=enc, local_geometry=True, space=SE3, state_features=9, velocity_dim=6)
    return VelocityField(frame, net).double()


@pytest.mark.parametrize("frame_cls,equivariant", [(Reduced, True), (World, False)])
@settings(max_examples=4)
@given(seed=st.integers(0, 2**31 - 1))
def test_pose_sampler_with_local_geometry_is_equivariant(frame_cls, equivariant, seed):
    """sample(T P, T x0) = T sample(P, x0) for the reduced field with the body's local geometry
    under the motions with zero residual roll, with the bridge prior; the world field is not."""
    g = torch.Generator().manual_seed(seed)
    task = random_task(g, batch=2, space=SE3)
    Q0, tau0 = random_rigid_motion(g, (2,), dtype=torch.float64)
    Q, tau = motion_with_roll(task["start"], task["goal"], Q0, tau0, torch.zeros(2, dtype=torch.float64))
    moved = transform_task(task, Q, tau, SE3)
    fm, f = FlowMatching(steps=3, prior_modes=8), local_field(frame_cls(space=SE3))
    x0 = fm.prior(task["start"], task["goal"], g, SE3)
    x = fm.sample(f, task["scene"], task["start"], task["goal"], x0=x0)
    x_T = fm.sample(f, moved["scene"], moved["start"], moved["goal"], x0=SE3.act(Q, tau, x0))
    Tx = SE3.act(Q, tau, x)
    err = max(float((x_T[..., :3] - Tx[..., :3]).abs().max()),
              float(quat_angle(x_T[..., 3:], Tx[..., 3:]).max()))
    assert (err < 1e-7) if equivariant else (err > BROKEN), err

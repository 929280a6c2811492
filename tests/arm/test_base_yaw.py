"""The base-yaw frame: exact equivariance under turns about the base axis, with the world frame as
the negative control."""
import pytest

pytest.importorskip("pytorch_kinematics")
pytest.importorskip("pybullet_data")

import numpy as np  # noqa: E402
import torch  # noqa: E402

from lit_symplan.benchmark.tabletop import make_tabletop_scenes  # noqa: E402
from lit_symplan.frames.base_yaw import BaseYaw, JointWorld, yaw_rotation  # noqa: E402
from lit_symplan.geometry.frames import transform_scene  # noqa: E402
from lit_symplan.geometry.panda import panda  # noqa: E402
from lit_symplan.geometry.spaces import ArmJoints, SE3Poses  # noqa: E402

ARM = ArmJoints()


def toy_field(x_f, t, scene_f, cond):
    """A fixed nonlinear 'network' reading states, time, the query and the obstacles."""
    obstacles = scene_f.sphere_centers.sum(1) @ torch.arange(1.0, 4.0, dtype=x_f.dtype)     # (B,)
    q = cond.query.sum(-1)
    return torch.tanh(x_f * (1 + t[:, None, None]) + q[:, None, None] + obstacles[:, None, None]) * x_f.cos()


def task(seed, B=3):
    m = panda()
    rng = np.random.default_rng(seed)
    lo, hi = m.lower.copy(), m.upper.copy()
    lo[0], hi[0] = lo[0] + 1.0, hi[0] - 1.0          # room for the turn below inside q1's limits
    s, g = (torch.as_tensor(rng.uniform(lo, hi, size=(B, 7))) for _ in range(2))
    x = s[:, None] + torch.linspace(0, 1, 16, dtype=torch.float64)[None, :, None] * (g - s)[:, None]
    x = x + 0.05 * torch.as_tensor(rng.normal(size=x.shape))
    scene = make_tabletop_scenes(range(250, 250 + B)).to_torch()
    return x, scene, s, g, torch.full((B,), 0.3, dtype=torch.float64)


def turned(alpha, x, scene, s, g):
    B = s.shape[0]
    Q = yaw_rotation(torch.full((B,), alpha, dtype=torch.float64))
    tau = torch.zeros(B, 3, dtype=torch.float64)
    return ARM.act(Q, tau, x), transform_scene(scene, Q, tau), ARM.act(Q, tau, s), ARM.act(Q, tau, g)


@pytest.mark.parametrize("frame,equivariant", [(BaseYaw(), True), (JointWorld(), False)])
@pytest.mark.parametrize("alpha", [0.4, -0.9])
def test_field_is_invariant_under_base_turns(frame, equivariant, alpha):
    x, scene, s, g, t = task(0)
    v = frame.evaluate(toy_field, x, t, scene, s, g)
    x2, scene2, s2, g2 = turned(alpha, x, scene, s, g)
    v2 = frame.evaluate(toy_field, x2, t, scene2, s2, g2)
    err = (v2 - v).abs().max().item()        # dq is unchanged by the turn: the field must be too
    assert (err < 1e-12) if equivariant else (err > 1e-3)
    xf, sf, cf = frame.to_frame(x, scene, s, g)
    xf2, sf2, cf2 = frame.to_frame(x2, scene2, s2, g2)
    same = (torch.allclose(xf, xf2, atol=1e-12)
            and torch.allclose(sf.box_rotations, sf2.box_rotations, atol=1e-12))
    assert same == equivariant


def test_frame_centres_q1_and_keeps_the_others():
    x, scene, s, g, _ = task(1)
    xf, _, cond = BaseYaw().to_frame(x, scene, s, g)
    assert torch.allclose(cond.query[:, 0], -cond.query[:, 7], atol=1e-12)            # s1_f = -g1_f
    assert torch.allclose(xf[..., 1:], x[..., 1:], atol=0)
    assert BaseYaw().cond_dim == 14


def test_turns_leaving_the_limits_are_caught_in_the_world():
    """The action is partial: a turn that pushes q1 past its limit gives a path the dense check fails."""
    from lit_symplan.geometry.arm_collision import arm_clearance
    m = panda()
    q = np.zeros((2, 7))
    q[:, 3], q[:, 5] = -1.5, 1.5
    q[:, 0] = m.upper[0] - 0.1
    Q = yaw_rotation(torch.tensor([0.3], dtype=torch.float64))
    x2 = ARM.act(Q, torch.zeros(1, 3, dtype=torch.float64), torch.as_tensor(q)[None])[0].numpy()
    empty = make_tabletop_scenes([250])[0].replace(sphere_centers=np.zeros((0, 3)), sphere_radii=np.zeros(0))
    assert arm_clearance(q, empty) >= 0 and arm_clearance(x2, empty) < 0


def test_frames_refuse_other_spaces():
    with pytest.raises(ValueError, match="ArmJoints"):
        BaseYaw(SE3Poses())


# ------------------------------------------------------------------------------- local geometry
def test_geometry_points_are_the_moving_spheres_by_forward_kinematics():
    """Checked against pytorch_kinematics' frames and the cover's own offsets, not our kernel."""
    from lit_symplan.geometry.panda_spheres import panda_spheres
    x, *_ = task(2)
    pts = ARM.geometry_points(x)                                               # (B, 16, S, 3)
    sph = panda_spheres()
    keep = np.flatnonzero(sph.moving)
    assert ARM.geometry_point_count == len(keep) == pts.shape[2]
    frames = panda().fk_torch(x.reshape(-1, 7))                                # (M, F, 4, 4)
    T = frames[:, sph.frame[keep]]                                             # (M, S, 4, 4)
    c = torch.as_tensor(sph.centre[keep], dtype=T.dtype)
    want = (T[..., :3, :3] @ c[..., None])[..., 0] + T[..., :3, 3]
    assert torch.allclose(pts.reshape(want.shape), want, atol=1e-9)


@pytest.mark.parametrize("frame,equivariant", [(BaseYaw(), True), (JointWorld(), False)])
def test_local_geometry_is_invariant_under_base_turns_in_the_base_yaw_frame(frame, equivariant):
    from lit_symplan.models.local_geometry import local_geometry_dim, local_geometry_features
    x, scene, s, g, _ = task(3)
    x2, scene2, s2, g2 = turned(0.7, x, scene, s, g)
    f1, f2 = (local_geometry_features(xf, sf, ARM) for xf, sf, _ in
              (frame.to_frame(x, scene, s, g), frame.to_frame(x2, scene2, s2, g2)))
    assert f1.shape == (3, 16, local_geometry_dim(ARM)) == (3, 16, 4 * ARM.geometry_point_count)
    d1, d2 = f1[..., 0::4], f2[..., 0::4]
    assert torch.allclose(d1, d2, atol=1e-9)          # the sdf at the spheres: the same in any frame
    err = (f2 - f1).abs().max().item()                # the gradients: equal only in the turning frame
    assert (err < 1e-9) if equivariant else (err > 1e-3)

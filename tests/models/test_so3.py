"""The world-frame SO(3) backbone: v(T x, t, T P) = Q v(x, t, P) for every rigid motion T = (Q, tau).

Untrained networks, the project's one helper (``frames.equivariance``); each claim has its
negative control: the plain trunk in the same world frame fails the same test, and a backbone
that ignored the boxes' orientation would pass the test with the boxes left unturned.
"""
import functools
import math

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from lit_symplan.frames import Conditioning, Translation, World
from lit_symplan.frames.equivariance import axial_fraction, equivariance_error, random_task, transform_task
from lit_symplan.geometry import transform_scene
from lit_symplan.geometry.scene import Scene
from lit_symplan.geometry.se3 import random_rigid_motion
from lit_symplan.models import (
    PointNetEncoder,
    SO3EquivariantTCN,
    SO3PointNetEncoder,
    VectorConv1d,
    VelocityField,
    tiny_network,
)

#: the targets: equivariant to this in fp32 (and to rounding in fp64), the plain trunk at least this far off
FP32_TOL, FP64_TOL, PLAIN_BROKEN = 1e-5, 1e-9, 1e-2
#: obstacle kinds: (spheres, boxes) in each random problem
KINDS = {"spheres_and_boxes": (3, 3), "spheres_only": (4, 0), "boxes_only": (0, 4)}


def tiny_so3(local_geometry: bool) -> SO3EquivariantTCN:
    return SO3EquivariantTCN(channels=16, n_blocks=2, time_dim=16, local_geometry=local_geometry,
                             encoder=SO3PointNetEncoder(32, 32, 2))


@functools.lru_cache(maxsize=None)
def field(kind: str, local_geometry: bool, dtype) -> VelocityField:
    torch.manual_seed(0)
    net = tiny_so3(local_geometry) if kind == "so3" else tiny_network(World(), local_geometry)
    return VelocityField(World(), net).to(dtype)


def task_and_motion(seed: int, dtype, obstacles: str = "spheres_and_boxes"):
    g = torch.Generator().manual_seed(seed)
    n_spheres, n_boxes = KINDS[obstacles]
    task = random_task(g, batch=2, n_spheres=n_spheres, n_boxes=n_boxes, dtype=dtype)
    Q, tau = random_rigid_motion(g, (2,), dtype=dtype)
    return task, Q, tau


@pytest.mark.parametrize("obstacles", list(KINDS))
@pytest.mark.parametrize("dtype", [torch.float64, torch.float32])
@pytest.mark.parametrize("local_geometry", [False, True])
@pytest.mark.parametrize("kind", ["so3", "plain"])
@settings(max_examples=4)
@given(seed=st.integers(0, 2**31 - 1))
def test_turning_and_shifting_the_problem_turns_the_field(kind, local_geometry, dtype, obstacles, seed):
    task, Q, tau = task_and_motion(seed, dtype, obstacles)
    err = equivariance_error(field(kind, local_geometry, dtype), task, Q, tau)
    if kind == "so3":
        assert err <= (FP32_TOL if dtype == torch.float32 else FP64_TOL), err
    else:                                              # the negative control: the plain world trunk
        assert err >= PLAIN_BROKEN, err


@pytest.mark.parametrize("local_geometry", [False, True])
@settings(max_examples=4)
@given(seed=st.integers(0, 2**31 - 1))
def test_the_boxes_orientation_is_read(local_geometry, seed):
    """Turning everything but the boxes' axes is not a symmetry of the problem: the field must see it."""
    task, Q, tau = task_and_motion(seed, torch.float64, "boxes_only")
    f = field("so3", local_geometry, torch.float64)
    moved = transform_task(task, Q, tau)
    sc = moved["scene"]
    unturned = dict(moved, scene=Scene(sc.sphere_centers, sc.sphere_radii, sc.box_centers,
                                       sc.box_half_extents, task["scene"].box_rotations, sc.sphere_count,
                                       sc.box_count))
    args = lambda t: (t["x"], t["t"], t["scene"], t["start"], t["goal"])   # noqa: E731
    with torch.no_grad():
        v_turned, v_unturned = f(*args(moved)), f(*args(unturned))
    assert (v_turned - v_unturned).abs().max() / v_turned.abs().max() > 1e-3


@pytest.mark.parametrize("local_geometry", [False, True])
def test_the_field_checked_is_not_trivially_equivariant(local_geometry):
    """A zero field, or one along the start-goal axis, is equivariant for free: this one is neither."""
    task, _, _ = task_and_motion(0, torch.float64)
    f = field("so3", local_geometry, torch.float64)
    assert axial_fraction(f, task) < 0.9
    with torch.no_grad():
        assert f(task["x"], task["t"], task["scene"], task["start"], task["goal"]).abs().max() > 1e-3


@settings(max_examples=5)
@given(seed=st.integers(0, 2**31 - 1))
def test_encoder_code_is_invariant_and_vector_code_turns(seed):
    torch.manual_seed(0)
    enc = SO3PointNetEncoder(16, 16, 2).double()
    task, Q, tau = task_and_motion(seed, torch.float64)
    q = torch.cat([task["start"], task["goal"]], -1)
    moved = transform_task(task, Q, tau)
    code, zv = enc(task["scene"], q)
    code_T, zv_T = enc(moved["scene"], torch.cat([moved["start"], moved["goal"]], -1))
    assert (code - code_T).abs().max() < 1e-10
    assert (zv_T - Q @ zv).abs().max() < 1e-10
    assert (zv_T - zv).abs().max() > 1e-6                      # it does turn


def test_vector_conv_is_one_real_conv_per_axis():
    torch.manual_seed(0)
    conv = VectorConv1d(3, 5, kernel_size=3, dilation=2).double()
    v = torch.randn(2, 3, 3, 11, dtype=torch.float64)
    out = conv(v)
    for axis in range(3):
        ref = torch.nn.functional.conv1d(v[:, axis], conv.weight, padding=2, dilation=2)
        assert torch.allclose(out[:, axis], ref)


def test_encoder_pools_nothing_from_padding_and_empty_scenes_have_a_code():
    """Padded slots change nothing; a scene with no obstacle gives the zero code, not NaN."""
    torch.manual_seed(0)
    enc = SO3PointNetEncoder(16, 16, 2).double()
    task, _, _ = task_and_motion(3, torch.float64)
    q = torch.cat([task["start"], task["goal"]], -1)
    sc = task["scene"]
    junk = Scene(sc.sphere_centers + 5 * (~sc.sphere_mask)[..., None], sc.sphere_radii, sc.box_centers,
                 sc.box_half_extents, sc.box_rotations, sc.sphere_count, sc.box_count)
    a, b = enc(sc, q), enc(junk, q)
    assert torch.equal(a[0], b[0]) and torch.allclose(a[1], b[1])
    empty = Scene(sc.sphere_centers, sc.sphere_radii, sc.box_centers, sc.box_half_extents, sc.box_rotations,
                  torch.zeros(2, dtype=torch.long), torch.zeros(2, dtype=torch.long))
    code, zv = enc(empty, q)
    assert torch.isfinite(code).all() and torch.isfinite(zv).all()


def test_bad_configurations_are_refused():
    with pytest.raises(ValueError, match="cond_dim must be 6"):
        VelocityField(Translation(), SO3EquivariantTCN(cond_dim=3))
    with pytest.raises(ValueError, match="SO3PointNetEncoder"):
        SO3EquivariantTCN(encoder=PointNetEncoder())
    with pytest.raises(ValueError, match="must be even"):
        SO3EquivariantTCN(channels=33)
    with pytest.raises(ValueError, match="n_layers >= 2"):
        SO3PointNetEncoder(n_layers=1)
    net = tiny_so3(False)
    task, _, _ = task_and_motion(0, torch.float32)
    with pytest.raises(ValueError, match=r"query \(s, g\)"):
        net(task["x"], task["t"], task["scene"], Conditioning(task["goal"] - task["start"]))


def test_rotation_by_90_degrees_about_an_axis_permutes_the_output_exactly():
    """A sanity anchor independent of random rotations: a quarter turn about z maps (x, y) -> (-y, x)."""
    f = field("so3", False, torch.float64)
    task, _, _ = task_and_motion(1, torch.float64)
    Q = torch.tensor([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], dtype=torch.float64)
    Q = Q.expand(2, 3, 3)
    assert equivariance_error(f, task, Q, torch.zeros(2, 3, dtype=torch.float64)) < FP64_TOL
    assert math.isfinite(equivariance_error(f, task, Q, torch.zeros(2, 3, dtype=torch.float64)))
    # and the scene is really turned by the helper (boxes included)
    moved = transform_scene(task["scene"], Q, torch.zeros(2, 3, dtype=torch.float64))
    assert torch.allclose(moved.box_rotations, Q[:, None] @ task["scene"].box_rotations)


@pytest.mark.parametrize("local_geometry", [False, True])
def test_the_residual_the_evaluation_reports_is_zero_for_it_and_not_for_the_plain_trunk(local_geometry):
    """``evaluate``'s residual r under SE(3) (eval.residual, K = 9 random rigid motions), fp32: the
    SO(3) backbone's is rounding, the plain world trunk's is not (the paper's world model: 0.088)."""
    from lit_symplan.eval.residual import residual
    task, _, _ = task_and_motion(5, torch.float32)
    g = torch.Generator().manual_seed(0)
    r_so3, r_plain = (residual(field(kind, local_geometry, torch.float32), task, K=9, action="se3",
                               generator=g)["r"] for kind in ("so3", "plain"))
    assert r_so3 < FP32_TOL and r_plain > PLAIN_BROKEN, (r_so3, r_plain)

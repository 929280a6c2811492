"""Body, SO(3)/SE(3) interpolation and the dense pose collision check."""
import numpy as np
import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st
from rigid_helpers import pose_geodesic

from lit_symplan.benchmark import make_scene
from lit_symplan.geometry import Scene, sdf
from lit_symplan.geometry.body import L_BODY_MAX_OFFSET, L_BODY_OFFSETS, sphere_centers
from lit_symplan.geometry.pose_collision import body_clearance, pose_clearance, pose_clearance_multi
from lit_symplan.geometry.poses import (
    check_poses,
    densify,
    pose_distance,
    resample_keep_vertices,
    segment_counts,
)
from lit_symplan.geometry.se3 import quat_to_matrix
from lit_symplan.geometry.so3 import (
    matrix_to_quat,
    quat_angle,
    quat_conj,
    quat_exp,
    quat_log,
    quat_mul,
    random_quaternion,
    slerp,
)

seeds = st.integers(0, 2**31 - 1)


def _rng_pose(rng, n=None):
    shape = () if n is None else (n,)
    p = rng.uniform(-0.8, 0.8, size=shape + (3,))
    q = rng.normal(size=shape + (4,))
    return np.concatenate([p, q / np.linalg.norm(q, axis=-1, keepdims=True)], -1)


def _empty_scene():
    return Scene(np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3, 3)))


def _box_scene(center, half):
    return Scene(np.zeros((0, 3)), np.zeros(0), np.array([center], float), np.array([half], float),
                 np.eye(3)[None])


# ------------------------------------------------------------------------------- the body
def test_body_has_trivial_symmetry():
    """No rotation but the identity maps the sphere set onto itself (negative control: a symmetric L)."""
    def symmetric_rotations(off):
        found = 0
        for perm_R in _candidate_rotations(off):
            moved = off @ perm_R.T
            d = np.linalg.norm(moved[:, None] - off[None], axis=-1).min(1)
            found += int(d.max() < 1e-9)
        return found
    assert symmetric_rotations(L_BODY_OFFSETS) == 1                    # identity only
    sym = np.array([[0, 0, 0], [.05, 0, 0], [.1, 0, 0], [0, .05, 0], [0, .1, 0]], float)
    sym -= sym.mean(0)
    assert symmetric_rotations(sym) == 2                              # the diagonal flip


def _candidate_rotations(off):
    """All rotations mapping an ordered triple of offsets onto another triple of offsets."""
    from itertools import permutations
    idx = [0, 1, 4] if np.linalg.matrix_rank(off[[0, 1, 4]]) >= 2 else [0, 1, 2]
    A = off[idx]
    out = []
    for p in permutations(range(len(off)), 3):
        B = off[list(p)]
        H = A.T @ B
        U, _, Vt = np.linalg.svd(H)
        D = np.diag([1, 1, np.sign(np.linalg.det(Vt.T @ U.T))])
        R = Vt.T @ D @ U.T
        if np.abs(A @ R.T - B).max() < 1e-9:
            out.append(R)
    uniq = []
    for R in out:
        if not any(np.abs(R - Q).max() < 1e-9 for Q in uniq):
            uniq.append(R)
    return uniq


def test_sphere_centers_match_numpy_and_torch():
    rng = np.random.default_rng(0)
    x = _rng_pose(rng, 4)
    R = quat_to_matrix(torch.as_tensor(x[:, 3:]))
    c_t = sphere_centers(torch.as_tensor(x[:, :3]), R)
    c_n = sphere_centers(x[:, :3], R.numpy())
    assert c_t.shape == (4, 5, 3)
    np.testing.assert_allclose(c_t.numpy(), c_n, atol=1e-12)
    # rigid: pairwise distances equal the body's
    d_body = np.linalg.norm(L_BODY_OFFSETS[:, None] - L_BODY_OFFSETS[None], axis=-1)
    np.testing.assert_allclose(np.linalg.norm(c_n[:, :, None] - c_n[:, None], axis=-1),
                               np.broadcast_to(d_body, (4, 5, 5)), atol=1e-12)


# ------------------------------------------------------------------------------- SO(3)
@given(seed=seeds)
def test_exp_log_roundtrip_and_slerp_geodesic(seed):
    g = torch.Generator().manual_seed(seed)
    a, b = random_quaternion(g, (2,)).unbind(0)
    rel = quat_mul(b, quat_conj(a))
    q = quat_exp(quat_log(rel))
    assert float(quat_angle(q, rel)) < 1e-7
    t = torch.tensor([0.0, 0.3, 1.0], dtype=torch.float64)
    s = slerp(a.expand(3, 4), b.expand(3, 4), t)
    assert torch.allclose(torch.linalg.norm(s, dim=-1), torch.ones(3, dtype=torch.float64), atol=1e-12)
    th = quat_angle(a, b)
    # constant speed along the geodesic: angle(a, s(t)) = t * angle(a, b)
    assert torch.allclose(quat_angle(a.expand(3, 4), s), t * th, atol=1e-7)
    assert float(quat_angle(s[-1], b)) < 1e-6


@given(seed=seeds)
def test_matrix_to_quat_inverts_quat_to_matrix(seed):
    q = random_quaternion(torch.Generator().manual_seed(seed), (8,))
    q2 = matrix_to_quat(quat_to_matrix(q))
    assert torch.allclose(quat_angle(q, q2), torch.zeros(8, dtype=q.dtype), atol=1e-6)


def test_small_angle_exp_log_finite():
    w = torch.tensor([[0.0, 0.0, 0.0], [1e-9, 0, 0]], dtype=torch.float64, requires_grad=True)
    q = quat_exp(w)
    quat_log(q).sum().backward()
    assert torch.isfinite(w.grad).all() and torch.allclose(quat_log(q), w.detach(), atol=1e-12)


# ------------------------------------------------------------------------------- poses
def test_geodesic_trajectory_endpoints_and_unit_quaternions():
    rng = np.random.default_rng(1)
    s, g = _rng_pose(rng), _rng_pose(rng)
    x = pose_geodesic(s, g)
    assert x.shape == (64, 7)
    np.testing.assert_array_equal(x[0], s)
    np.testing.assert_array_equal(x[-1], g)
    np.testing.assert_allclose(np.linalg.norm(x[:, 3:], axis=-1), 1.0, atol=1e-12)
    # equal SE(3) steps along the geodesic
    d = pose_distance(x[:-1], x[1:])
    np.testing.assert_allclose(d, d.mean(), rtol=1e-6)


def test_check_poses_rejects_bad_input():
    with pytest.raises(ValueError, match="non-unit"):
        check_poses("x", np.array([0, 0, 0, 2.0, 0, 0, 0]))
    with pytest.raises(ValueError, match="shape"):
        check_poses("x", np.zeros((4, 3)))
    with pytest.raises(ValueError, match="NaN"):
        check_poses("x", np.array([np.nan, 0, 0, 1.0, 0, 0, 0]))


@given(seed=seeds)
def test_densify_bounds_every_sphere_step(seed):
    """Consecutive dense samples move no sphere more than the spacing (the dense check's rule)."""
    rng = np.random.default_rng(seed)
    path = _rng_pose(rng, 5)
    D = torch.as_tensor(densify(path, spacing=0.01))
    c = sphere_centers(D[:, :3], quat_to_matrix(D[:, 3:]))
    step = torch.linalg.norm(c[1:] - c[:-1], dim=-1).max()
    assert float(step) <= 0.01 + 1e-9
    # negative control: one sub-step per segment violates it
    C = torch.as_tensor(path)
    c0 = sphere_centers(C[:, :3], quat_to_matrix(C[:, 3:]))
    assert float(torch.linalg.norm(c0[1:] - c0[:-1], dim=-1).max()) > 0.01


def test_resample_keep_vertices_traces_the_same_curve():
    rng = np.random.default_rng(3)
    path = _rng_pose(rng, 6)
    r = resample_keep_vertices(path, 64)
    assert r.shape == (64, 7)
    # every original vertex is a waypoint; total SE(3) length unchanged
    for v in path:
        assert np.abs(r - v).max(-1).min() < 1e-12 or quat_angle(torch.as_tensor(r[:, 3:]),
                                                                 torch.as_tensor(v[3:])).min() < 1e-9
    L0 = pose_distance(path[:-1], path[1:]).sum()
    L1 = pose_distance(r[:-1], r[1:]).sum()
    assert abs(L0 - L1) < 1e-9 * max(L0, 1)
    with pytest.raises(ValueError, match="more than"):
        resample_keep_vertices(_rng_pose(rng, 70), 64)


# ------------------------------------------------------------------------------- collision
def test_numba_check_matches_torch_reference():
    scene = make_scene(257)
    rng = np.random.default_rng(4)
    paths = np.stack([pose_geodesic(*_rng_pose(rng, 2)) for _ in range(6)])
    c_nb = pose_clearance(paths, scene)
    ref = []
    for x in paths:
        D = torch.as_tensor(densify(x))
        ref.append(float(sdf(sphere_centers(D[:, :3], quat_to_matrix(D[:, 3:])),
                             scene.to_torch()).min()) - 0.03)
    np.testing.assert_allclose(c_nb, ref, atol=1e-9)
    # the multi-scene front end agrees
    from lit_symplan.benchmark import make_scenes
    c_multi = pose_clearance_multi(paths, np.zeros(6, int), make_scenes([257]))
    np.testing.assert_allclose(c_multi, c_nb, atol=1e-12)


def test_check_catches_a_sphere_crossing_a_box_between_waypoints():
    """Both waypoints free, the body's long arm swings through a thin box in between.

    The rotation about z sweeps the arm tip (offset 0.09 along x) through a box placed on its
    arc; the position does not move, so a waypoint-only (or position-only) check sees nothing.
    """
    box = _box_scene([0.0, 0.09, 0.0], [0.015, 0.015, 0.2])          # on the tip's arc at 90 deg
    a = np.array([0, 0, 0, 1.0, 0, 0, 0])                             # tip at (0.09, -0.01, 0)
    th = np.pi                                                         # half turn about z
    b = np.array([0, 0, 0, np.cos(th / 2 * 0.999), 0, 0, np.sin(th / 2 * 0.999)])
    path = np.stack([a, b])
    assert (body_clearance(path, box) > 0).all()                       # both waypoints are free
    assert pose_clearance(path, box) < 0                               # the swept body is not
    # negative control: a box off the arc is not hit
    far = _box_scene([0.0, 0.5, 0.5], [0.015, 0.015, 0.05])
    assert pose_clearance(path, far) > 0
    # and a position-only densification (spheres carried at fixed orientation) misses it
    D = np.concatenate([np.linspace(a[:3], b[:3], 50), np.tile(a[3:], (50, 1))], 1)
    assert pose_clearance(D, box) > 0


def test_check_catches_translation_through_a_box():
    box = _box_scene([0.0, 0.0, 0.0], [0.01, 0.3, 0.3])
    a, b = np.array([-0.3, 0, 0, 1.0, 0, 0, 0]), np.array([0.3, 0, 0, 1.0, 0, 0, 0])
    assert (body_clearance(np.stack([a, b]), box) > 0).all()
    assert pose_clearance(np.stack([a, b]), box) < 0
    assert pose_clearance(np.stack([a, b]), _empty_scene()) == np.inf


def test_segment_counts_rule():
    a = np.array([0, 0, 0, 1.0, 0, 0, 0])
    b = np.array([0.1, 0, 0, np.cos(0.25), np.sin(0.25), 0, 0])      # 0.1 + 0.5 rad
    n = segment_counts(np.stack([a, b]), 0.01)
    assert int(n[0]) == int(np.ceil((0.1 + 0.5 * L_BODY_MAX_OFFSET) / 0.01))


def test_bad_inputs_raise():
    scene = make_scene(0)
    with pytest.raises(ValueError, match=r"\(\.\.\., N, 7\)"):
        pose_clearance(np.zeros((4, 3)), scene)
    with pytest.raises(ValueError, match="spacing"):
        pose_clearance(np.zeros((2, 7)), scene, spacing=0.0)


def test_geodesic_trajectory_is_the_space_geodesic():
    from lit_symplan.geometry.spaces import geodesic_trajectory
    rng = np.random.default_rng(3)
    s, g = _rng_pose(rng, 4), _rng_pose(rng, 4)
    x = geodesic_trajectory(s, g)
    assert x.shape == (4, 64, 7)
    np.testing.assert_array_equal(x[1], pose_geodesic(s[1], g[1]))

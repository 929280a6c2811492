"""The query frame (paper Sec. 3.2): endpoints, SO(3), the 2/3 bound and Proposition 1.

Every property runs on the real rule (``query_frame``) and on negative controls that must fail
it (helpers in ``lit_symplan.geometry.testing``); float64 is exact to rounding, float32 is
checked to tol[float32] (the conftest fixture).
"""
import numpy as np
import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

from lit_symplan.geometry import (
    QueryFrame,
    Scene,
    from_frame_points,
    from_frame_vectors,
    query_frame,
    roll,
    scene_from_frame,
    scene_to_frame,
    sdf,
    to_frame_points,
    to_frame_vectors,
)
from lit_symplan.geometry.testing import (
    assert_property,
    denominator,
    endpoint_error,
    frame_axis_from_position,
    frame_origin_at_start,
    frame_perturbed_axis,
    frame_without_midpoint,
    residual_error,
    rigid_motions,
    rotation_error,
    tasks,
)

DTYPES = [torch.float64, torch.float32]


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("rule,holds", [(query_frame, True), (frame_without_midpoint, False),
                                        (frame_origin_at_start, False), (frame_perturbed_axis, False)])
@given(task=tasks())
def test_endpoints(rule, holds, dtype, task, tol):
    """Phi(s) = (-l/2, 0, 0), Phi(g) = (+l/2, 0, 0)."""
    s, g = task
    if not holds:   # a control must fail on a batch it can fail on: shift it off the origin
        s, g = s + 0.5, g + 0.5
    assert_property(endpoint_error(rule, s, g, dtype), holds, tol[dtype] * 10, what="endpoints")


@pytest.mark.parametrize("dtype", DTYPES)
@given(task=tasks())
def test_rotation_is_proper(dtype, task, tol):
    R, _, _ = query_frame(torch.tensor(task[0], dtype=dtype), torch.tensor(task[1], dtype=dtype))
    assert_property(rotation_error(R), True, tol[dtype], what="R in SO(3)")
    # control: the frame's rows as [u, u x n, n] form a reflection (det = -1), which must be caught
    assert_property(rotation_error(R[:, [0, 2, 1]]), False, tol[dtype], what="R in SO(3)")


@pytest.mark.parametrize("rule,holds", [("argmin", True), ("argmax", False), ("fixed", False)])
@given(task=tasks(batch=64))
def test_denominator_bound(rule, holds, task):
    """|u x e_k|^2 = 1 - u_k^2 >= 2/3 for every direction with k = argmin |u_i|."""
    s, g = task
    u = torch.tensor(g - s)
    u = torch.cat([u / torch.linalg.norm(u, dim=-1, keepdim=True),
                   torch.eye(3, dtype=torch.float64)])     # axis directions: where controls break
    shortfall = (2 / 3 - denominator(u, rule)).clamp(min=0).max()
    assert_property(shortfall, holds, 1e-12, margin=0.1, what="|u x e_k|^2 >= 2/3")


def test_query_frame_takes_the_least_aligned_axis():
    """query_frame's own second axis n = u x e_k / |u x e_k| has n_k = 0: k must be argmin |u_i|
    (the rule the bound above holds for); so its denominator 1 - u_k^2 is >= 2/3."""
    rng = np.random.default_rng(0)
    s, g = rng.uniform(-1, 1, (2000, 3)), rng.uniform(-1, 1, (2000, 3))
    R, _, _ = query_frame(torch.tensor(s), torch.tensor(g))
    u, n = R[:, 0], R[:, 1]
    a = u.abs().sort(-1).values
    clear = (a[:, 1] - a[:, 0]) > 1e-6                     # no tie for the least-aligned axis
    k_used = n.abs().argmin(-1)
    assert torch.all(n.abs().amin(-1) < 1e-12)
    assert torch.equal(k_used[clear], u.abs().argmin(-1)[clear])
    assert (1 - u.gather(-1, k_used[:, None])[:, 0] ** 2).min() >= 2 / 3 - 1e-12


def test_denominator_bound_is_tight():
    """The bound is attained on the diagonals: 2/3 is the best constant, not a loose one."""
    u = torch.tensor([[1.0, 1.0, 1.0], [-1.0, 1.0, -1.0]], dtype=torch.float64) / np.sqrt(3)
    assert torch.allclose(denominator(u), torch.full((2,), 2 / 3, dtype=torch.float64), atol=1e-15)


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("rule,holds", [(query_frame, True), (frame_origin_at_start, True),
                                        (frame_axis_from_position, True),
                                        (frame_without_midpoint, False), (frame_perturbed_axis, False)])
@given(task=tasks(), T=rigid_motions())
def test_proposition_1(rule, holds, dtype, task, T, tol):
    """Phi_{TP} o T o Phi_P^{-1} = R_1(theta): a rotation about the first axis, for every T."""
    err, _ = residual_error(rule, *task, *T, dtype=dtype)
    assert_property(err, holds, tol[dtype] * 100, what="Proposition 1")


@pytest.mark.parametrize("rule,holds", [(query_frame, True), (frame_without_midpoint, True),
                                        (frame_axis_from_position, False)])
@given(task=tasks(), t=st.tuples(*[st.floats(-3, 3)] * 3))
def test_translation_gives_zero_roll(rule, holds, task, t):
    """A translation-only T leaves the frame's rotation unchanged: theta = 0 (to rounding).

    The control reads the world position for its second axis, so a translation rolls it."""
    t = torch.tensor(t, dtype=torch.float64)
    if not holds:
        t = t + torch.tensor([0.5, 0.2, -0.4], dtype=torch.float64)   # keep t away from 0
    s, g = task
    # Near an argmin tie (two |u_i| within rounding) the rounding of (g + t) - (s + t) may pick the
    # other axis: the rule is discontinuous there (the paper's topological obstruction), so theta
    # jumps by a multiple of pi/2. Such rows are left to the exact dyadic test below.
    a = np.sort(np.abs((g - s) / np.linalg.norm(g - s, axis=-1, keepdims=True)), axis=-1)
    keep = torch.from_numpy(a[:, 1] - a[:, 0] > 1e-9)
    _, theta = residual_error(rule, s, g, torch.eye(3, dtype=torch.float64), t)
    assert_property(theta[keep].abs().max(), holds, 1e-12, what="theta = 0 under translation")


@given(a=st.lists(st.integers(-64, 64), min_size=9, max_size=9))
def test_translation_roll_is_exactly_zero(a):
    """With dyadic coordinates the arithmetic is exact: R_{TP} equals R_P bit for bit, so theta = 0."""
    s = torch.tensor(a[0:3], dtype=torch.float64) / 8
    g = torch.tensor(a[3:6], dtype=torch.float64) / 8
    t = torch.tensor(a[6:9], dtype=torch.float64) / 4
    if torch.equal(s, g):
        g = g + torch.tensor([0.125, 0.0, 0.0], dtype=torch.float64)
    R, m, l = query_frame(s, g)
    R2, m2, l2 = query_frame(s + t, g + t)
    assert torch.equal(R, R2) and torch.equal(m2, m + t) and torch.equal(l, l2)
    _, theta = residual_error(query_frame, s, g, torch.eye(3, dtype=torch.float64), t)
    assert float(theta.abs().max()) < 1e-15        # the checker's own inv() rounding, not the frame's


def test_residual_detects_a_wrong_roll_axis():
    """Control for the residual checker itself: a rotation about the second axis is not R_1."""
    c, s_ = np.cos(0.3), np.sin(0.3)
    R2 = torch.tensor([[c, 0, s_], [0, 1, 0], [-s_, 0, c]], dtype=torch.float64)
    ident = lambda s, g: (torch.eye(3, dtype=torch.float64).expand(len(s), 3, 3), torch.zeros_like(s),
                          torch.ones(len(s), dtype=torch.float64))
    err, _ = residual_error(ident, torch.zeros(1, 3), torch.ones(1, 3), R2, torch.zeros(3))
    assert_property(err, False, 1e-9, what="rotation about the first axis")
    err, theta = residual_error(ident, torch.zeros(1, 3), torch.ones(1, 3),
                                roll(torch.tensor(0.3, dtype=torch.float64)), torch.zeros(3))
    assert_property(err, True, 1e-12)
    assert abs(float(theta[0]) - 0.3) < 1e-12


def test_roll_is_R1():
    th = torch.tensor([0.0, 0.4, -2.0, np.pi], dtype=torch.float64)
    R = roll(th)
    assert rotation_error(R) < 1e-14
    e1 = torch.tensor([1.0, 0, 0], dtype=torch.float64)
    assert torch.allclose(R @ e1, e1.expand(4, 3), atol=0)
    assert torch.allclose(R[1, 1:, 1:],
                          torch.tensor([[np.cos(0.4), -np.sin(0.4)], [np.sin(0.4), np.cos(0.4)]],
                                                     dtype=torch.float64), atol=1e-15)
    assert torch.allclose(roll(th[1]) @ roll(th[2]), roll(th[1] + th[2]), atol=1e-14)
    assert isinstance(roll(np.array(0.1)), np.ndarray)


def test_frame_matches_design_formula():
    """R^T = [u n u x n] with k = argmin |u_i| and n = u x e_k / |u x e_k|, on a worked example."""
    s, g = np.array([0.1, -0.2, 0.3]), np.array([0.9, 0.2, -0.1])
    R, m, l = query_frame(s, g)
    u = (g - s) / np.linalg.norm(g - s)
    k = np.argmin(np.abs(u))
    n = np.cross(u, np.eye(3)[k])
    n /= np.linalg.norm(n)
    np.testing.assert_allclose(R, np.stack([u, n, np.cross(u, n)]), atol=1e-15)
    np.testing.assert_allclose(m, (s + g) / 2, atol=0)
    assert abs(l - np.linalg.norm(g - s)) < 1e-15 and isinstance(R, np.ndarray)


# ------------------------------------------------------------------ to_frame / from_frame


@given(task=tasks(), seed=st.integers(0, 2 ** 31))
def test_points_vectors_round_trip(task, seed):
    """to/from frame are inverse, points move by Phi, free vectors by R alone (batched)."""
    s, g = (torch.tensor(a) for a in task)
    R, m, _ = query_frame(s, g)
    gen = torch.Generator().manual_seed(seed)
    p = torch.randn(len(s), 5, 64, 3, generator=gen, dtype=torch.float64)      # (B, K, N, 3) trajectories
    p_f = to_frame_points(p, R, m)
    assert torch.allclose(from_frame_points(p_f, R, m), p, atol=1e-12)
    v_f = to_frame_vectors(p, R)
    assert torch.allclose(from_frame_vectors(v_f, R), p, atol=1e-12)
    # differences of points are free vectors: the two actions agree on them, and only on them
    assert torch.allclose(p_f[:, :, 1:] - p_f[:, :, :-1], to_frame_vectors(p[:, :, 1:] - p[:, :, :-1], R),
                          atol=1e-12)
    assert (to_frame_vectors(p, R) - p_f).abs().max() > 1e-3          # control: vectors are not points
    # QueryFrame wraps the same maps
    qf = QueryFrame(s, g)
    assert torch.allclose(qf.points(p), p_f, atol=0) and torch.allclose(qf.points_to_world(p_f), p,
                                                                        atol=1e-12)
    assert torch.allclose(qf.vectors_to_world(qf.vectors(p)), p, atol=1e-12)


def _random_scene(gen, S=4, B=3):
    from lit_symplan.geometry import random_rotation
    return Scene(torch.rand(S, 3, generator=gen, dtype=torch.float64) * 2 - 1,
                 torch.rand(S, generator=gen, dtype=torch.float64) * 0.3 + 0.05,
                 torch.rand(B, 3, generator=gen, dtype=torch.float64) * 2 - 1,
                 torch.rand(B, 3, generator=gen, dtype=torch.float64) * 0.3 + 0.05,
                 random_rotation(gen, (B,)))


@given(task=tasks(batch=1), seed=st.integers(0, 2 ** 31))
def test_scene_to_frame_preserves_sdf(task, seed):
    """sdf_{Phi O}(Phi p) = sdf_O(p): the frame carries the whole task, obstacles included."""
    s, g = (torch.tensor(a[0]) for a in task)
    R, m, _ = query_frame(s, g)
    gen = torch.Generator().manual_seed(seed)
    scene = _random_scene(gen)
    p = torch.rand(200, 3, generator=gen, dtype=torch.float64) * 2.4 - 1.2
    scene_f = scene_to_frame(scene, R, m)
    assert torch.allclose(sdf(to_frame_points(p, R, m), scene_f), sdf(p, scene), atol=1e-12)
    back = scene_from_frame(scene_f, R, m)
    for k in ("sphere_centers", "box_centers", "box_rotations"):
        assert torch.allclose(getattr(back, k), getattr(scene, k), atol=1e-12)
    assert torch.equal(scene_f.sphere_radii, scene.sphere_radii)
    assert torch.equal(scene_f.box_half_extents, scene.box_half_extents)
    # control: box axes carried as points (translated too) is wrong and is detected
    wrong = scene_f.replace(box_rotations=scene_f.box_rotations + 0.1)
    assert (sdf(to_frame_points(p, R, m), wrong, validate=False) - sdf(p, scene)).abs().max() > 1e-3
    with pytest.raises(ValueError, match="not orthonormal"):                  # validated by default
        sdf(to_frame_points(p, R, m), wrong)


def test_batched_scene_to_frame():
    """A batch of E queries with a batched scene: each environment gets its own frame."""
    gen = torch.Generator().manual_seed(3)
    scenes = [_random_scene(gen) for _ in range(3)]
    batch = Scene.stack(scenes)
    s = torch.rand(3, 3, generator=gen, dtype=torch.float64) - 1
    g = torch.rand(3, 3, generator=gen, dtype=torch.float64)
    R, m, _ = query_frame(s, g)
    bf = scene_to_frame(batch, R, m)
    for e in range(3):
        one = scene_to_frame(scenes[e], R[e], m[e])
        assert torch.allclose(bf[e].sphere_centers, one.sphere_centers, atol=1e-14)
        assert torch.allclose(bf[e].box_rotations, one.box_rotations, atol=1e-14)

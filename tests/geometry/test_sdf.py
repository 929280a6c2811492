"""Signed distance: closed forms, a brute-force reference, 1-Lipschitz, rigid invariance,
gradients (closed form vs autograd vs numba), torch vs numba, padded batches.

Each geometric claim has a negative control: a plausible wrong sdf that the same check rejects.
"""
import numpy as np
import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

from lit_symplan.benchmark import make_scene, make_scenes
from lit_symplan.geometry import (
    Scene,
    apply_points,
    apply_scene,
    compiled,
    primitive_distances,
    random_rigid_motion,
    random_rotation,
    sdf,
    sdf_and_grad,
)
from lit_symplan.geometry.testing import assert_property
from lit_symplan.geometry.testing import exact_cdist as cdist

seeds = st.integers(0, 2 ** 31)
F64 = torch.float64


def random_scene(seed, S=5, B=5, dtype=F64) -> Scene:
    gen = torch.Generator().manual_seed(seed)
    return Scene(torch.rand(S, 3, generator=gen, dtype=F64) * 1.6 - 0.8,
                 torch.rand(S, generator=gen, dtype=F64) * 0.3 + 0.05,
                 torch.rand(B, 3, generator=gen, dtype=F64) * 1.6 - 0.8,
                 torch.rand(B, 3, generator=gen, dtype=F64) * 0.35 + 0.02,
                 random_rotation(gen, (B,))).to(dtype=dtype)


def random_points(seed, n, bound=1.3, dtype=F64):
    gen = torch.Generator().manual_seed(seed + 1)
    return (torch.rand(n, 3, generator=gen, dtype=F64) * 2 * bound - bound).to(dtype)


# ------------------------------------------------------------------ wrong fields (controls)

def box_sdf_transposed(p, c, h, R):
    """Control: local coordinates by R instead of R^T (a classic bug)."""
    q = (torch.einsum("ij,pj->pi", R, p - c)).abs() - h
    return torch.linalg.norm(q.clamp(min=0), dim=-1) + q.amax(-1).clamp(max=0)


def box_sdf_l1(p, c, h, R):
    """Control: outside distance in the L1 norm (a bound, not a distance; not 1-Lipschitz)."""
    q = (torch.einsum("ji,pj->pi", R, p - c)).abs() - h
    return q.clamp(min=0).sum(-1) + q.amax(-1).clamp(max=0)


def box_sdf(p, c, h, R):
    """The library's box field for a single box."""
    return sdf(p, Scene(torch.zeros(0, 3, dtype=p.dtype), torch.zeros(0, dtype=p.dtype),
                        c[None], h[None], R[None]))


# ------------------------------------------------------------------ closed forms

@given(seed=seeds)
def test_sphere_closed_form(seed):
    gen = torch.Generator().manual_seed(seed)
    c, r = torch.randn(3, generator=gen, dtype=F64), torch.rand((), generator=gen, dtype=F64) + 0.1
    p = random_points(seed, 100)
    d = sdf(p, Scene(c[None], r[None], torch.zeros(0, 3, dtype=F64), torch.zeros(0, 3, dtype=F64),
                     torch.zeros(0, 3, 3, dtype=F64)))
    assert torch.allclose(d, torch.linalg.norm(p - c, dim=-1) - r, atol=1e-13, rtol=0)   # a few ulps


@pytest.mark.parametrize("field,exact", [(box_sdf, True), (box_sdf_transposed, False)])
@given(seed=seeds)
def test_box_against_projection(field, exact, seed):
    """Outside: sdf = |p - proj(p)| with proj(p) = c + R clamp(R^{-1}(p - c), -h, h); inside:
    sdf = -min_i (h_i - |local_i|). R^{-1} by a linear solve, independent of the code's R^T."""
    gen = torch.Generator().manual_seed(seed)
    c = torch.randn(3, generator=gen, dtype=F64) * 0.3
    h = torch.rand(3, generator=gen, dtype=F64) * 0.4 + 0.05
    R = rotation_far_from_symmetric(gen)
    p = random_points(seed, 400, bound=1.0)
    local = torch.linalg.solve(R, (p - c).T).T
    proj = c + (R @ local.clamp(-h, h).T).T
    inside = (local.abs() < h).all(-1)
    ref = torch.where(inside, -(h - local.abs()).amin(-1), torch.linalg.norm(p - proj, dim=-1))
    err = (field(p, c, h, R) - ref).abs().max()
    assert_property(err, exact, 1e-12, what="box sdf = closed form")


def rotation_far_from_symmetric(gen):
    """A rotation by an angle in [0.5, 2.5] rad about a random axis, so R^T differs from R
    clearly (R^T = R only at angles 0 and pi) and the transposed control cannot pass by luck."""
    axis = torch.randn(3, generator=gen, dtype=F64)
    axis = axis / torch.linalg.norm(axis)
    angle = 0.5 + 2.0 * torch.rand((), generator=gen, dtype=F64)
    K = torch.zeros(3, 3, dtype=F64)
    K[0, 1], K[0, 2], K[1, 2] = -axis[2], axis[1], -axis[0]
    K = K - K.T
    return torch.eye(3, dtype=F64) + torch.sin(angle) * K + (1 - torch.cos(angle)) * K @ K


def _box_surface(c, h, R, n):
    """Dense grid of n x n samples on each of the 6 faces -> (6 n^2, 3) world points."""
    a = torch.linspace(-1, 1, n, dtype=F64)
    uu, vv = torch.meshgrid(a, a, indexing="ij")
    uu, vv = uu.reshape(-1), vv.reshape(-1)
    faces = []
    for i in range(3):
        j, k = [x for x in range(3) if x != i]
        for sgn in (-1.0, 1.0):
            loc = torch.zeros(n * n, 3, dtype=F64)
            loc[:, i] = sgn * h[i]
            loc[:, j] = uu * h[j]
            loc[:, k] = vv * h[k]
            faces.append(loc)
    return c + torch.cat(faces) @ R.T


def _sphere_surface(c, r, n):
    """Fibonacci-lattice samples on a sphere -> (n, 3)."""
    i = torch.arange(n, dtype=F64) + 0.5
    phi, th = torch.arccos(1 - 2 * i / n), np.pi * (1 + 5 ** 0.5) * i
    return c + r * torch.stack([torch.cos(th) * torch.sin(phi), torch.sin(th) * torch.sin(phi),
                                torch.cos(phi)], -1)


@pytest.mark.parametrize("broken,exact", [(False, True), (True, False)])
@given(seed=seeds)
def test_union_against_brute_force(broken, exact, seed):
    """Outside the union, sdf = distance to the union = min over primitive surfaces; the
    surface is sampled densely (sampling error <= delta), so delta bounds sdf from both sides."""
    scene = random_scene(seed, S=3, B=3)
    n = 48
    surf = [_sphere_surface(c, r, 6000) for c, r in zip(scene.sphere_centers, scene.sphere_radii)]
    surf += [_box_surface(c, h, R, n) for c, h, R in
             zip(scene.box_centers, scene.box_half_extents, scene.box_rotations)]
    surf = torch.cat(surf)
    # sampling error: half a grid-cell diagonal on boxes, a lattice gap on spheres
    delta = max(float(scene.box_half_extents.max()) * 2 ** 0.5 / (n - 1),
                float(scene.sphere_radii.max()) * 0.05)
    p = random_points(seed, 300, bound=1.2)
    d = sdf(p, scene)
    if broken:   # control: a scene whose boxes are read with R instead of R^T
        d = sdf(p, scene.replace(box_rotations=scene.box_rotations.transpose(-1, -2)))
    outside = sdf(p, scene) > 0
    brute = cdist(p[outside], surf).amin(-1)
    # brute >= true distance always; brute <= true + delta
    err = torch.maximum(d[outside] - brute, brute - d[outside] - delta).clamp(min=0).max()
    assert_property(err, exact, 1e-12, margin=1e-3, what="sdf = distance to the union")


@given(seed=seeds)
def test_sign_inside(seed):
    """Negative exactly inside some primitive (membership tested independently of the sdf)."""
    scene = random_scene(seed)
    p = random_points(seed, 2000, bound=1.0)
    in_s = (cdist(p, scene.sphere_centers) < scene.sphere_radii).any(-1)
    local = torch.linalg.solve(scene.box_rotations[None],
                               (p[:, None] - scene.box_centers[None])[..., None])[..., 0]
    in_b = (local.abs() < scene.box_half_extents[None]).all(-1).any(-1)
    assert torch.equal(sdf(p, scene) < 0, in_s | in_b)


@pytest.mark.parametrize("field,lipschitz", [(box_sdf, True), (box_sdf_l1, False),
                                             (lambda *a: 1.01 * box_sdf(*a), False)])
@given(seed=seeds)
def test_box_one_lipschitz(field, lipschitz, seed):
    """|d(p) - d(q)| <= |p - q|, tested on close and far pairs."""
    gen = torch.Generator().manual_seed(seed)
    c = torch.zeros(3, dtype=F64)
    h = torch.rand(3, generator=gen, dtype=F64) * 0.4 + 0.05
    R = random_rotation(gen)
    p = random_points(seed, 4000, bound=1.0)
    q = p + torch.randn(4000, 3, generator=gen, dtype=F64) * torch.tensor([0.01, 0.3],
                                                                          dtype=F64).repeat(2000)[:, None]
    ratio = (field(p, c, h, R) - field(q, c, h, R)).abs() / torch.linalg.norm(p - q, dim=-1)
    assert_property((ratio - 1).clamp(min=0).max(), lipschitz, 1e-9, margin=1e-3, what="1-Lipschitz")


@given(seed=seeds)
def test_scene_one_lipschitz(seed):
    scene = random_scene(seed)
    p = random_points(seed, 3000)
    q = random_points(seed + 7, 3000)
    ratio = (sdf(p, scene) - sdf(q, scene)).abs() / torch.linalg.norm(p - q, dim=-1)
    assert float(ratio.max()) <= 1 + 1e-12


@pytest.mark.parametrize("dtype", [F64, torch.float32])
@pytest.mark.parametrize("rotate_axes,invariant", [(True, True), (False, False)])
@given(seed=seeds)
def test_rigid_invariance(rotate_axes, invariant, dtype, seed):
    """sdf_{TO}(T p) = sdf_O(p) for T in SE(3). Control: move the boxes' centres but not their axes."""
    scene = random_scene(seed)
    gen = torch.Generator().manual_seed(seed + 3)
    R, t = random_rigid_motion(gen)
    R, t = R.to(dtype), t.to(dtype)
    sc = scene.to(dtype=dtype)
    p = random_points(seed, 500, dtype=dtype)
    moved = apply_scene(R, t, sc)
    if not rotate_axes:
        moved = moved.replace(box_rotations=sc.box_rotations)
    err = (sdf(apply_points(R, t, p), moved) - sdf(p, sc)).abs().max()
    assert_property(err, invariant, 1e-12 if dtype == F64 else 2e-6, what="rigid invariance")


def test_empty_scene_is_infinite_and_numpy_in_numpy_out():
    e = Scene(np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3, 3)))
    d = sdf(np.zeros((4, 3)), e)
    assert isinstance(d, np.ndarray) and np.all(np.isinf(d)) and d.shape == (4,)
    s = make_scene(3)
    p = np.random.default_rng(0).uniform(-1, 1, (2, 5, 3))
    d = sdf(p, s)
    assert isinstance(d, np.ndarray) and d.shape == (2, 5)
    assert np.allclose(d, sdf(torch.from_numpy(p), s).numpy(), atol=0)
    ds, db = primitive_distances(p, s)
    assert ds.shape == (2, 5, 20) and db.shape == (2, 5, 20)


# ------------------------------------------------------------------ gradients

@pytest.mark.parametrize("dtype", [F64, torch.float32])
@given(env=st.integers(0, 299), seed=seeds)
def test_gradient_closed_form_autograd_numba(env, seed, dtype):
    """Closed-form gradient = autograd gradient = numba gradient; |grad| = 1 (eikonal),
    inside boxes included (about a third of these points are inside an obstacle)."""
    scene = make_scene(env)
    p = random_points(seed, 400, bound=1.0, dtype=dtype).requires_grad_(True)
    d = sdf(p, scene)
    (g_auto,) = torch.autograd.grad(d.sum(), p)
    d_cf, g_cf = sdf_and_grad(p.detach(), scene)
    d_nb, g_nb = compiled.sdf_grad_points(p.detach().double().numpy(), *compiled.scene_arrays(scene))
    tol = 1e-10 if dtype == F64 else 1e-5
    assert (d < 0).any() and (d > 0).any()
    assert torch.allclose(d_cf, d.detach(), atol=tol, rtol=0)
    assert torch.allclose(g_cf, g_auto, atol=tol, rtol=0)
    assert np.allclose(d_nb, d.detach().double().numpy(), atol=tol, rtol=0)
    # numba works in float64. Against a float32 gradient, compare only where float32 is well
    # conditioned: away from near-ties between primitives and from box edges, where the
    # direction q+/|q+| amplifies float32 rounding by |local| / |q+|.
    ok = np.ones(len(p), bool)
    if dtype != F64:
        p64 = p.detach().double()
        ds, db = primitive_distances(p64, scene)
        two = torch.cat([ds, db], -1).topk(2, largest=False).values
        c_b, R_b, h_b = (torch.as_tensor(x) for x in (scene.box_centers, scene.box_rotations,
                                                      scene.box_half_extents))
        q = torch.einsum("bji,pbj->pbi", R_b, p64[:, None] - c_b[None]).abs() - h_b[None]
        edge = ((q > -1e-2) & (q < 1e-2)).sum(-1) >= 2
        ok = ((two[:, 1] - two[:, 0] > 1e-4) & ~edge.any(-1)).numpy()
        assert ok.mean() > 0.5
    assert np.allclose(g_nb[ok], g_cf.double().numpy()[ok], atol=tol, rtol=0)
    assert torch.allclose(torch.linalg.norm(g_cf, dim=-1), torch.ones(400, dtype=dtype), atol=tol)


@given(seed=seeds)
def test_gradient_matches_finite_differences(seed):
    """The gradient is the field's derivative (control: a wrong-signed gradient is rejected)."""
    scene = random_scene(seed)
    p = random_points(seed, 200)
    _, g = sdf_and_grad(p, scene)
    eps = 1e-6
    fd = torch.stack([(sdf(p + eps * e, scene) - sdf(p - eps * e, scene)) / (2 * eps)
                      for e in torch.eye(3, dtype=F64)], -1)
    ok = (fd - g).abs().amax(-1) < 1e-5
    assert ok.float().mean() > 0.99          # a few points may straddle a medial set within eps
    assert ((fd + g).abs().amax(-1) < 1e-5).float().mean() < 0.01


# ------------------------------------------------------------------ torch vs numba

@pytest.mark.parametrize("perturb,agree", [(False, True), (True, False)])
@given(env=st.integers(0, 299), seed=seeds)
def test_torch_matches_numba(env, seed, perturb, agree):
    """The compiled sdf equals the torch reference to 1e-6 (control: one box rotated wrongly)."""
    scene = make_scene(env)
    p = random_points(seed, 2000, bound=1.1)
    ref = sdf(p, scene).numpy()
    arrs = list(compiled.scene_arrays(scene))
    if perturb:
        arrs[4] = arrs[4].copy()
        arrs[4][0] = arrs[4][0].T
    err = np.abs(compiled.sdf_points(p.numpy(), *arrs) - ref).max()
    assert_property(err, agree, 1e-6, what="numba sdf = torch sdf")
    if agree:
        one = compiled.sdf_point(*p[0].tolist(), *arrs, len(arrs[1]), len(arrs[3]))
        assert abs(one - ref[0]) < 1e-12


# ------------------------------------------------------------------ padded batches

@pytest.mark.parametrize("use_counts,padding_ignored", [(True, True), (False, False)])
def test_padded_obstacles_never_matter(use_counts, padding_ignored):
    """A stacked batch of scenes with different counts equals each scene alone; padded entries
    (zero-size obstacles at the origin) would matter if the counts were ignored (control)."""
    scenes = [make_scene(250, n_spheres=20, n_boxes=20), make_scene(251, n_spheres=3, n_boxes=7),
              make_scene(252, n_spheres=0, n_boxes=2), make_scene(253, n_spheres=5, n_boxes=0)]
    batch = Scene.stack(scenes)
    if not use_counts:
        batch = batch.replace(sphere_count=None, box_count=None)
    gen = torch.Generator().manual_seed(0)
    p = torch.rand(4, 300, 3, generator=gen, dtype=F64) * 0.2 - 0.1     # near the origin
    ref = torch.stack([sdf(p[e], s) for e, s in enumerate(scenes)])
    err = (sdf(p, batch, validate=use_counts) - ref).abs().max()
    assert_property(err, padding_ignored, 1e-14, what="padded obstacles ignored")
    if not use_counts:                      # validated, zero-size obstacles without counts are refused
        with pytest.raises(ValueError, match="zero radius"):
            sdf(p, batch)
    if use_counts:
        d, g = sdf_and_grad(p, batch.to_torch())
        ref_g = torch.stack([sdf_and_grad(p[e], s)[1] for e, s in enumerate(scenes)])
        assert torch.allclose(d, ref, atol=1e-14) and torch.allclose(g, ref_g, atol=1e-14)


@pytest.mark.parametrize("n_spheres,n_boxes", [(4, 0), (0, 3)])
def test_stacked_scenes_without_one_kind_of_obstacle(n_spheres, n_boxes):
    """A stack whose scenes all lack boxes (or spheres) has a zero-width padded axis; its masks
    must still broadcast (they used a -1 reshape that 0 elements cannot resolve)."""
    scenes = [make_scene(e, n_spheres=n_spheres, n_boxes=n_boxes) for e in (260, 261)]
    batch = Scene.stack(scenes)
    p = torch.rand(2, 50, 3, generator=torch.Generator().manual_seed(1), dtype=F64) * 2 - 1
    ref = torch.stack([sdf(p[e], s) for e, s in enumerate(scenes)])
    assert torch.allclose(sdf(p, batch), ref, atol=1e-14)
    d, g = sdf_and_grad(p, batch.to_torch())
    ref_g = torch.stack([sdf_and_grad(p[e], s)[1] for e, s in enumerate(scenes)])
    assert torch.allclose(d, ref, atol=1e-14) and torch.allclose(g, ref_g, atol=1e-14)


def test_batched_scene_shape_errors():
    batch = make_scenes([250, 251])
    with pytest.raises(ValueError, match="leading dim 2"):
        sdf(np.zeros((3, 10, 3)), batch)
    with pytest.raises(ValueError, match="last dimension 3"):
        sdf(np.zeros((2, 10, 2)), batch)


def test_values_kernel_matches_torch_on_padded_batches_and_empty_rows():
    """``sdf_and_grad_values`` (the numba row kernel on the CPU) equals ``sdf_and_grad`` in float64
    on a stacked batch with different counts, a row of padding only (sdf +inf, gradient 0 in
    both), points inside boxes and at a sphere centre; float32 points come back float32."""
    from lit_symplan.geometry.sdf import sdf_and_grad_values
    scenes = [make_scene(250, n_spheres=20, n_boxes=20), make_scene(251, n_spheres=3, n_boxes=7),
              make_scene(252, n_spheres=0, n_boxes=0), make_scene(253, n_spheres=5, n_boxes=0)]
    batch = Scene.stack(scenes).to_torch()
    p = torch.rand(4, 2, 300, 3, generator=torch.Generator().manual_seed(3), dtype=F64) * 2 - 1
    p[0, 0, 0] = batch.sphere_centers[0, 0]                     # a sphere centre: the e_x subgradient
    p[1, 0, 0] = batch.box_centers[1, 0]                        # a box centre: the nearest face
    d_ref, g_ref = sdf_and_grad(p, batch)
    d, g = sdf_and_grad_values(p, batch)
    assert d.shape == d_ref.shape and g.shape == g_ref.shape and d.dtype == F64
    assert torch.equal(torch.isinf(d), torch.isinf(d_ref)) and torch.isinf(d[2]).all()
    fin = torch.isfinite(d_ref)
    assert torch.allclose(d[fin], d_ref[fin], atol=1e-12) and torch.allclose(g, g_ref, atol=1e-12)
    assert (g[2] == 0).all() and (g_ref[2] == 0).all()
    d32, g32 = sdf_and_grad_values(p.float(), batch.to(dtype=torch.float32))
    assert d32.dtype == torch.float32 and torch.allclose(g32.double(), g_ref, atol=1e-5)
    with pytest.raises(ValueError, match="batched over E"):
        sdf_and_grad_values(p[:3], batch)
    # negative control: the kernel told every row is full reads the padding as obstacles
    full = batch.replace(sphere_count=None, box_count=None)
    d_bad, _ = sdf_and_grad_values(p, full)
    assert not torch.allclose(d_bad[1:], d_ref[1:].clamp(max=1e9), atol=1e-6)


def test_values_kernel_is_opaque_to_torch_compile():
    """The kernel is a registered op: a compiled function that reads it gives the eager values."""
    from lit_symplan.geometry.sdf import sdf_and_grad_values
    batch = Scene.stack([make_scene(e) for e in (0, 1)]).to_torch(torch.float32)
    p = torch.rand(2, 64, 3, generator=torch.Generator().manual_seed(4)) * 2 - 1

    def features(x):
        d, g = sdf_and_grad_values(x, batch)
        return d.clamp(-1, 1)[..., None] * g

    assert torch.allclose(torch.compile(features, dynamic=False)(p), features(p), atol=1e-6)

"""Scene conversions, stacking and indexing; SE(3) utilities."""
import numpy as np
import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

from lit_symplan.benchmark import make_scene
from lit_symplan.geometry import (
    SCENE_KEYS,
    Scene,
    apply_points,
    apply_scene,
    apply_trajectory,
    apply_vectors,
    quat_to_matrix,
    random_rigid_motion,
    random_rotation,
    roll,
    sdf,
)
from lit_symplan.geometry.testing import assert_property, rotation_error

F64 = torch.float64


def _equal(a: Scene, b: Scene, atol=0.0):
    for k in SCENE_KEYS:
        x, y = np.asarray(a.to_numpy().__dict__[k]), np.asarray(b.to_numpy().__dict__[k])
        assert x.shape == y.shape and np.allclose(x, y, atol=atol, rtol=0), k


@pytest.mark.parametrize("dtype", [torch.float64, torch.float32])
def test_numpy_torch_round_trip(dtype):
    s = make_scene(12)
    t = s.to_torch(dtype=dtype)
    assert t.is_torch and t.sphere_centers.dtype == dtype and not s.is_torch
    back = t.to_numpy()
    _equal(back, s, atol=0 if dtype == torch.float64 else 1e-7)
    assert back.sphere_centers.dtype == np.float64
    assert t.to(dtype=torch.float64).sphere_radii.dtype == torch.float64


def test_stack_and_index():
    scenes = [make_scene(0), make_scene(1, n_spheres=4, n_boxes=9), make_scene(2, n_spheres=0, n_boxes=0)]
    b = Scene.stack(scenes)
    assert b.is_batched and len(b) == 3 and b.batch_shape == (3,)
    assert b.sphere_centers.shape == (3, 20, 3) and b.box_rotations.shape == (3, 20, 3, 3)
    assert b.sphere_count.tolist() == [20, 4, 0] and b.box_count.tolist() == [20, 9, 0]
    assert b.sphere_mask.sum() == 24 and b.box_mask.sum() == 29
    for e, s in enumerate(scenes):
        _equal(b[e], s)                                                # padding dropped on int index
    sub = b[1:]
    assert len(sub) == 2 and sub.sphere_count.tolist() == [4, 0]
    bt = Scene.stack([s.to_torch() for s in scenes])
    assert bt.is_torch and torch.equal(bt.box_count, torch.tensor([20, 9, 0]))
    _equal(bt[1], scenes[1])
    with pytest.raises(IndexError):
        scenes[0][0]
    with pytest.raises(ValueError, match="empty"):
        Scene.stack([])
    with pytest.raises(ValueError, match="unbatched"):
        Scene.stack([b])


def test_repeat_dict_and_npz_round_trip(tmp_path):
    s = make_scene(4)
    r = s.repeat(3)
    assert r.batch_shape == (3,) and np.array_equal(r.box_rotations[2], s.box_rotations)
    assert torch.equal(s.to_torch().repeat(2).sphere_radii[1], s.to_torch().sphere_radii)
    np.savez(tmp_path / "s.npz", **s.as_dict())
    _equal(Scene.from_dict(np.load(tmp_path / "s.npz")), s)
    b = Scene.stack([s, make_scene(5, n_spheres=2)])
    b2 = Scene.from_dict(b.as_dict())
    assert b2.sphere_count.tolist() == [20, 2]
    summ = s.summary()
    assert summ["spheres"] == 20 and summ["boxes"] == 20 and 0 < summ["volume_fraction_upper_bound"] < 1


# ------------------------------------------------------------------ SE(3)

def test_random_rotation_is_proper_and_haar():
    """Proper rotations; Haar measure has E[R] = 0. Control: rolls about one axis have E[R] != 0."""
    gen = torch.Generator().manual_seed(0)
    R = random_rotation(gen, (20000,))
    assert rotation_error(R) < 1e-12
    assert_property(R.mean(0).abs().max(), True, 0.03, what="E[R] = 0 (Haar)")
    rolls = roll(torch.rand(20000, generator=gen, dtype=F64) * 2 * np.pi)
    assert_property(rolls.mean(0).abs().max(), False, 0.03, margin=0.5, what="E[R] = 0 (Haar)")
    # trace of a Haar rotation: E[tr R] = 0, E[tr^2] = 1 (the angle density (1 - cos)/pi)
    tr = R.diagonal(dim1=-2, dim2=-1).sum(-1)
    assert abs(float(tr.mean())) < 0.05 and abs(float((tr ** 2).mean()) - 1) < 0.05


@given(seed=st.integers(0, 2 ** 31))
def test_quaternions(seed):
    gen = torch.Generator().manual_seed(seed)
    q = torch.randn(2, 4, generator=gen, dtype=F64)
    q = q / torch.linalg.norm(q, dim=-1, keepdim=True)
    R = quat_to_matrix(q)
    assert rotation_error(R) < 1e-12
    assert torch.allclose(quat_to_matrix(-q), R, atol=1e-15)                   # double cover
    w1, v1, w2, v2 = q[0, 0], q[0, 1:], q[1, 0], q[1, 1:]
    prod = torch.cat([(w1 * w2 - v1 @ v2)[None], w1 * v2 + w2 * v1 + torch.linalg.cross(v1, v2)])
    assert torch.allclose(quat_to_matrix(prod), R[0] @ R[1], atol=1e-12)       # a homomorphism
    half = torch.tensor([np.cos(0.35), np.sin(0.35), 0, 0], dtype=F64)
    assert torch.allclose(quat_to_matrix(half), roll(torch.tensor(0.7, dtype=F64)), atol=1e-15)


@given(seed=st.integers(0, 2 ** 31))
def test_rigid_motion_actions(seed):
    """Points move by R p + t, free vectors by R, trajectories waypointwise; distances kept;
    a scene moved with the points keeps every sdf value (control: translating the vectors)."""
    gen = torch.Generator().manual_seed(seed)
    R, t = random_rigid_motion(gen, (4,))
    x = torch.randn(4, 64, 3, generator=gen, dtype=F64)
    y = apply_trajectory(R, t, x)
    assert torch.allclose(y, torch.einsum("bij,bnj->bni", R, x) + t[:, None], atol=1e-14)
    d = lambda z: torch.linalg.norm(z[:, 1:] - z[:, :-1], dim=-1)
    assert torch.allclose(d(y), d(x), atol=1e-12)
    v = x[:, 1:] - x[:, :-1]
    assert torch.allclose(apply_vectors(R, v), y[:, 1:] - y[:, :-1], atol=1e-12)
    assert (apply_points(R, t, v) - (y[:, 1:] - y[:, :-1])).abs().max() > 1e-3   # control
    R1, t1 = R[0], t[0]
    scene = make_scene(seed % 300)
    p = x[0]
    assert torch.allclose(sdf(apply_points(R1, t1, p), apply_scene(R1, t1, scene)), sdf(p, scene), atol=1e-12)

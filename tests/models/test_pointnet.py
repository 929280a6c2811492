"""Obstacle encoders: any number of obstacles, padding masked out, order irrelevant."""
import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

from lit_symplan.frames.equivariance import random_task
from lit_symplan.geometry import Scene
from lit_symplan.models import PointNetEncoder, SO2PointNetEncoder, masked_max, obstacle_features


def padded(scene: Scene, extra: int, garbage: float = 5.0) -> Scene:
    """The same scene with ``extra`` more padded slots holding garbage values."""
    g = torch.Generator().manual_seed(1)
    def pad(x, shape):
        return torch.cat([x, garbage * torch.randn(x.shape[0], extra, *shape, generator=g, dtype=x.dtype)], 1)
    return Scene(pad(scene.sphere_centers, (3,)), pad(scene.sphere_radii, ()), pad(scene.box_centers, (3,)),
                 pad(scene.box_half_extents, (3,)), pad(scene.box_rotations, (3, 3)),
                 scene.sphere_count, scene.box_count)


def encoders():
    torch.manual_seed(0)
    return [PointNetEncoder(16, 16, 2).double(), SO2PointNetEncoder(16, 16, 2).double()]


def code(enc, scene):
    out = enc(scene)
    return out[0] if isinstance(out, tuple) else out


@pytest.mark.parametrize("i", [0, 1])
@given(seed=st.integers(0, 2**31 - 1), extra=st.integers(1, 5))
def test_padding_changes_nothing(i, seed, extra):
    enc = encoders()[i]
    scene = random_task(torch.Generator().manual_seed(seed))["scene"]
    a, b = enc(scene), enc(padded(scene, extra))
    for x, y in zip(a if isinstance(a, tuple) else (a,), b if isinstance(b, tuple) else (b,)):
        assert (x - y).abs().max() < 1e-12
    # negative control: the same garbage counted as real obstacles does change the code
    p = padded(scene, extra)
    p = Scene(p.sphere_centers, p.sphere_radii, p.box_centers, p.box_half_extents, p.box_rotations)
    assert (code(enc, p) - code(enc, scene)).abs().max() > 1e-6


@pytest.mark.parametrize("i", [0, 1])
def test_permutation_invariant(i):
    enc = encoders()[i]
    scene = random_task(torch.Generator().manual_seed(3), n_spheres=5, n_boxes=4, pad=0)["scene"]
    ps, pb = torch.randperm(5), torch.randperm(4)
    perm = Scene(scene.sphere_centers[:, ps], scene.sphere_radii[:, ps], scene.box_centers[:, pb],
                 scene.box_half_extents[:, pb], scene.box_rotations[:, pb])
    assert (code(enc, perm) - code(enc, scene)).abs().max() < 1e-12


@pytest.mark.parametrize("n", [8, 20, 40])
def test_any_number_of_obstacles(n):
    enc = PointNetEncoder(16, 16, 2)
    scene = random_task(torch.Generator().manual_seed(n), n_spheres=n // 2, n_boxes=n - n // 2,
                        dtype=torch.float32)["scene"]
    f, mask = obstacle_features(scene)
    assert f.shape == (2, n + 2, 18) and int(mask.sum()) == 2 * n
    assert enc(scene).shape == (2, 16)


def test_features_are_typed():
    scene = random_task(torch.Generator().manual_seed(0), n_spheres=2, n_boxes=2, pad=0)["scene"]
    f, _ = obstacle_features(scene)
    assert torch.equal(f[0, 0, :3], scene.sphere_centers[0, 0]) and f[0, 0, 3] == scene.sphere_radii[0, 0]
    assert torch.equal(f[0, 2, 4:7], scene.box_half_extents[0, 0])
    assert torch.equal(f[0, 2, 7:16], scene.box_rotations[0, 0].reshape(9))
    assert f[0, 0, 16] == 1 and f[0, 2, 17] == 1 and f[0, 0, 17] == 0


def test_empty_rows_pool_to_zero():
    h = torch.randn(2, 4, 3)
    mask = torch.tensor([[True, False, True, False], [False] * 4])
    out = masked_max(h, mask)
    assert torch.equal(out[1], torch.zeros(3)) and torch.equal(out[0], torch.maximum(h[0, 0], h[0, 2]))


def test_query_dim_mismatch_is_an_error():
    scene = random_task(torch.Generator().manual_seed(0))["scene"].to(dtype=torch.float32)
    with pytest.raises(ValueError, match="query_dim=6"):
        PointNetEncoder(16, 16, 2, query_dim=6)(scene, None)
    with pytest.raises(ValueError, match="set query_dim=6"):
        PointNetEncoder(16, 16, 2)(scene, torch.zeros(2, 6))

"""Dense resampling (spacing 0.01), clearance, the collision-free mask, torch vs numba."""
import numpy as np
import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

from lit_symplan.benchmark import heldout_problems, make_scene, make_scenes
from lit_symplan.constants import ROBOT_RADIUS, SPACING
from lit_symplan.geometry import (
    Scene,
    collision_free,
    compiled,
    path_clearance,
    resample_path,
    resample_paths_padded,
    sdf,
)
from lit_symplan.geometry.testing import assert_property
from lit_symplan.geometry.testing import exact_cdist as cdist

seeds = st.integers(0, 2 ** 31)
F64 = torch.float64


def random_paths(seed, batch=8, n=64, step=0.03, dtype=F64):
    """Random-walk paths (batch, n, 3) with steps of varied length (some >> spacing)."""
    gen = torch.Generator().manual_seed(seed)
    lengths = step * torch.rand(batch, n - 1, 1, generator=gen, dtype=F64) * 3
    d = torch.randn(batch, n - 1, 3, generator=gen, dtype=F64)
    d = d / torch.linalg.norm(d, dim=-1, keepdim=True) * lengths
    x0 = torch.rand(batch, 1, 3, generator=gen, dtype=F64) - 0.5
    return torch.cat([x0, x0 + d.cumsum(1)], 1).to(dtype)


def coverage_gap(path, samples):
    """max over the polyline (sampled 40x per segment, endpoints of every sub-interval too)
    of the distance to the nearest tested sample."""
    t = torch.linspace(0, 1, 41, dtype=path.dtype)[1:-1]
    seg = path[1:] - path[:-1]
    dense = (path[:-1, None] + t[None, :, None] * seg[:, None]).reshape(-1, 3)
    mids = 0.5 * (samples[1:] + samples[:-1])                 # the worst points lie between samples
    q = torch.cat([dense, mids, path])
    return float(cdist(q, samples).amin(-1).max())


@pytest.mark.parametrize("rule,covers", [("ceil", True), ("waypoints", False), ("floor", False)])
@given(seed=seeds)
def test_every_point_within_half_spacing(rule, covers, seed):
    """Every point of the polyline lies within spacing/2 = 0.005 of a tested sample.

    Controls: testing the waypoints alone, or splitting segments into floor(L/0.01) parts."""
    path = random_paths(seed, batch=1, n=16, step=0.03)[0]
    if rule == "ceil":
        samples = resample_path(path)
    elif rule == "waypoints":
        samples = path
    else:
        parts = []
        for a, b in zip(path[:-1], path[1:]):
            k = max(1, int(torch.linalg.norm(b - a) // SPACING))
            parts.append(a + torch.linspace(0, 1, k + 1, dtype=F64)[:, None] * (b - a))
        samples = torch.cat(parts)
    excess = coverage_gap(path, samples) - SPACING / 2
    assert_property(max(excess, 0.0), covers, 1e-12, margin=1e-4, what="coverage within 0.005")


@given(seed=seeds)
def test_resample_structure(seed):
    """Endpoints and waypoints kept, consecutive samples <= spacing apart, on the polyline."""
    path = random_paths(seed, batch=1, n=10)[0]
    r = resample_path(path)
    assert torch.equal(r[0], path[0]) and torch.allclose(r[-1], path[-1], atol=1e-15)
    assert float(torch.linalg.norm(r[1:] - r[:-1], dim=-1).max()) <= SPACING + 1e-12
    assert cdist(path, r).amin(-1).max() < 1e-14                 # every waypoint is a sample
    n = torch.clamp(torch.ceil(torch.linalg.norm(path[1:] - path[:-1], dim=-1) / SPACING), min=1)
    assert len(r) == 1 + int(n.sum())
    rn = resample_path(path.numpy())
    assert isinstance(rn, np.ndarray) and np.allclose(rn, r.numpy(), atol=0)


@given(seed=seeds)
def test_padded_resampling_has_the_same_samples(seed):
    """The batched padded version holds exactly resample_path's sample set (repeats only)."""
    paths = random_paths(seed, batch=3, n=12)
    dense = resample_paths_padded(paths)
    for b in range(3):
        r = resample_path(paths[b])
        assert cdist(dense[b], r).amin(-1).max() < 1e-14
        assert cdist(r, dense[b]).amin(-1).max() < 1e-14


def test_resample_errors():
    with pytest.raises(ValueError, match="spacing"):
        resample_path(np.zeros((4, 3)), spacing=0)
    with pytest.raises(ValueError, match="shape"):
        resample_path(np.zeros((1, 3)))
    with pytest.raises(ValueError, match="NaN"):
        resample_path(np.array([[0, 0, 0], [np.nan, 0, 0]]))
    with pytest.raises(ValueError, match="shape"):
        path_clearance(np.zeros((4, 2)), make_scene(0))
    with pytest.raises(ValueError, match="NaN or inf"):
        path_clearance(np.full((64, 3), np.inf), make_scene(0))


@pytest.mark.parametrize("dtype", [F64, torch.float32])
@given(env=st.integers(0, 299), seed=seeds)
def test_clearance_torch_matches_numba(env, seed, dtype):
    """path_clearance (torch) = min_sdf_along_paths (numba) - rho to 1e-6, and equals the min of
    sdf - rho over resample_path's samples (the definition)."""
    scene = make_scene(env)
    paths = random_paths(seed, batch=6, dtype=dtype)
    c = path_clearance(paths, scene)
    c_nb = compiled.min_sdf_along_paths(paths.double().numpy(), scene) - ROBOT_RADIUS
    tol = 1e-6 if dtype == F64 else 2e-5
    assert np.abs(c.double().numpy() - c_nb).max() < tol
    c0 = float((sdf(resample_path(paths[0].double()), scene) - ROBOT_RADIUS).min())
    assert abs(c0 - c_nb[0]) < 1e-12
    assert torch.equal(collision_free(paths, scene), c >= 0)
    assert np.array_equal(collision_free(paths.double().numpy(), scene), c_nb >= 0)


def test_clearance_is_differentiable():
    scene = make_scene(5)
    x = random_paths(1, batch=2).requires_grad_(True)
    path_clearance(x, scene).sum().backward()
    assert torch.isfinite(x.grad).all() and (x.grad.abs().sum((-1, -2)) > 0).all()


def test_batched_clearance_torch_numba_and_held_out_paths():
    """Batched scenes: path_clearance (E, K, N, 3) = per-env = clearance_multi (numba)."""
    envs = [250, 251, 252]
    batch = make_scenes(envs)
    probs = [p for p in heldout_problems(envs=envs, pairs=4)]
    s = np.stack([p.start for p in probs]).reshape(3, 4, 3)
    g = np.stack([p.goal for p in probs]).reshape(3, 4, 3)
    lam = np.linspace(0, 1, 64)[:, None]
    x = s[:, :, None] + lam * (g - s)[:, :, None]                              # (3, 4, 64, 3) straight lines
    c = path_clearance(x, batch)
    assert c.shape == (3, 4)
    for e, env in enumerate(envs):
        assert np.allclose(c[e], path_clearance(x[e], make_scene(env)), atol=0)
    env_idx = np.repeat(np.arange(3), 4)
    c_nb = compiled.clearance_multi(x.reshape(12, 64, 3), env_idx, batch)
    assert np.abs(c_nb - c.reshape(-1)).max() < 1e-6
    # endpoints of held-out problems are free, so every clearance is bounded by theirs
    assert np.all(c <= sdf(s, batch) - ROBOT_RADIUS + 1e-12)


# ------------------------------------------------------------------ the planted thin box

def thin_box_scene(half_thickness):
    return Scene(np.zeros((0, 3)), np.zeros(0), np.zeros((1, 3)),
                 np.array([[half_thickness, 0.5, 0.5]]), np.eye(3)[None])


@pytest.mark.parametrize("half_thickness", [0.002, 1e-5])
def test_collision_free_catches_a_segment_through_a_thin_box(half_thickness):
    """Waypoints all free (each >= 0.045 from the wall), one segment crosses it: colliding.
    Control: checking the waypoints alone calls the path free."""
    scene = thin_box_scene(half_thickness)
    x = np.linspace(-0.05 - 0.1 * 31, 0.05 + 0.1 * 31, 64)          # waypoint spacing 0.1 skips x = 0
    path = np.stack([x, np.full(64, 0.1), np.zeros(64)], -1)
    wp_clear = sdf(path, scene) - ROBOT_RADIUS
    assert wp_clear.min() > 0.015                                   # control: the waypoints say "free"
    assert not collision_free(path, scene)
    assert path_clearance(path, scene) < -0.02 + half_thickness + 0.005
    assert not collision_free(torch.from_numpy(path), scene.to_torch())
    assert compiled.min_sdf_along_paths(path, scene) - ROBOT_RADIUS < 0
    arrs = compiled.scene_arrays(scene)
    assert not compiled.segment_free(*path[31], *path[32], ROBOT_RADIUS, *arrs, 0, 1, 1e-3)
    assert compiled.segment_free(*path[0], *path[1], ROBOT_RADIUS, *arrs, 0, 1, 1e-3)
    # the same path moved clear of the wall (y = 0.6 > 0.5 + rho) is free by every check
    clear = path + np.array([0, 0.6, 0])
    assert collision_free(clear, scene) and compiled.min_sdf_along_paths(clear, scene) > ROBOT_RADIUS


@given(seed=seeds, env=st.integers(0, 299))
def test_segment_free_agrees_with_dense_check(seed, env):
    """Conservative advancement (min_step 1e-4) agrees with a 1e-4-resampled check on segments
    whose clearance is not within 1e-4 of zero."""
    scene = make_scene(env)
    arrs = compiled.scene_arrays(scene)
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(-1, 1, (2, 40, 3)) * np.array([1, 1, 1])
    b = a + 0.2 * (b - a)
    for i in range(40):
        dense = compiled.min_sdf_along_paths(np.stack([a[i], b[i]]), scene, spacing=1e-4) - ROBOT_RADIUS
        if abs(dense) < 1e-4:
            continue
        assert compiled.segment_free(*a[i], *b[i], ROBOT_RADIUS, *arrs, len(arrs[1]), len(arrs[3]),
                                     1e-4) == (dense > 0)


def test_segment_free_guards():
    """min_step <= 0 is refused (it could loop forever at a grazing contact); NaN is a collision."""
    arrs = compiled.scene_arrays(thin_box_scene(0.01))
    with pytest.raises(ValueError, match="min_step must be positive"):
        compiled.segment_free(0, 0.9, 0, 1, 0.9, 0, ROBOT_RADIUS, *arrs, 0, 1, 0.0)
    assert not compiled.segment_free(np.nan, 0.9, 0, 1, 0.9, 0, ROBOT_RADIUS, *arrs, 0, 1, 1e-3)
    assert compiled.segment_free(-1, 0.9, 0, 1, 0.9, 0, ROBOT_RADIUS, *arrs, 0, 1, 1e-3)

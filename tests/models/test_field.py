"""VelocityField: the world pipeline, its boundary checks and the scene-code diagnostic."""
import pytest
import torch

from lit_symplan.benchmark import make_scene, training_pairs
from lit_symplan.frames import FrameAveraging, QueryConditioned, Reduced, Translation, World
from lit_symplan.frames.equivariance import random_task
from lit_symplan.geometry import Scene, query_frame, scene_to_frame, sdf_and_grad, to_frame_points
from lit_symplan.models import DilatedTCN, PointNetEncoder, VelocityField, local_geometry_features


def tiny_field(frame, **kw):
    torch.manual_seed(0)
    enc = PointNetEncoder(16, 16, 2, query_dim=frame.obstacle_query_dim)
    return VelocityField(frame, DilatedTCN(channels=16, n_blocks=2, dilations=(1, 2), cond_dim=frame.cond_dim,
                                           time_dim=16, encoder=enc, **kw))


def one_env_many_queries(n=24):
    scene = make_scene(251)
    s, g = training_pairs(251, n)
    sc = Scene.stack([scene] * n).to_torch(dtype=torch.float32)
    return sc, torch.as_tensor(s, dtype=torch.float32), torch.as_tensor(g, dtype=torch.float32)


@pytest.mark.parametrize("frame,constant", [(World(), True), (Translation(), False),
                                            (QueryConditioned(), False), (Reduced(), False)])
def test_scene_code_within_environment_std(frame, constant):
    """Paper Sec. 5.2: the world encoder's code is constant across queries (std 0.000000)."""
    sc, s, g = one_env_many_queries()
    with torch.no_grad():
        code = tiny_field(frame).scene_code(sc, s, g)
    std = float(code.std(0).mean())
    print(f"\n{type(frame).__name__}: within-environment code std {std:.6f}")
    assert code.shape == (24, 16)
    assert (std == 0.0) if constant else (std > 1e-3)


def test_forward_checks_its_inputs():
    f = tiny_field(Reduced()).double()
    task = random_task(torch.Generator().manual_seed(0))
    x, t, scene, s, g = task["x"], task["t"], task["scene"], task["start"], task["goal"]
    assert f(x, t, scene, s, g).shape == x.shape
    with pytest.raises(ValueError, match="x_t must be"):
        f(x[0], t, scene, s, g)
    with pytest.raises(ValueError, match="t must be"):
        f(x, t[:1], scene, s, g)
    with pytest.raises(ValueError, match="start/goal"):
        f(x, t, scene, s[:1], g)
    with pytest.raises(ValueError, match="degenerate query"):
        f(x, t, scene, s, s)


def test_mismatched_parts_are_refused():
    with pytest.raises(ValueError, match="cond_dim: 1"):
        VelocityField(Reduced(), DilatedTCN(channels=16, n_blocks=1, cond_dim=6))
    with pytest.raises(ValueError, match="query_dim: 6"):
        VelocityField(QueryConditioned(), DilatedTCN(channels=16, n_blocks=1, cond_dim=6))


def test_local_geometry_is_sdf_and_its_gradient_in_the_frame():
    task = random_task(torch.Generator().manual_seed(0))
    R, m, _ = query_frame(task["start"], task["goal"])
    x_f, scene_f = to_frame_points(task["x"], R, m), scene_to_frame(task["scene"], R, m)
    feats = local_geometry_features(x_f, scene_f)
    d, grad = sdf_and_grad(task["x"], task["scene"])                  # in the world
    assert torch.allclose(feats[..., 0], d.clamp(max=1.0), atol=1e-12)
    assert torch.allclose(feats[..., 1:], torch.einsum("bij,bnj->bni", R, grad), atol=1e-12)


def test_frame_averaging_with_k1_is_the_plain_field():
    f = tiny_field(Reduced()).double()
    fa = VelocityField(FrameAveraging(Reduced(), k=1), f.network)
    task = random_task(torch.Generator().manual_seed(0))
    args = (task["x"], task["t"], task["scene"], task["start"], task["goal"])
    assert torch.allclose(f(*args), fa(*args), atol=1e-12)

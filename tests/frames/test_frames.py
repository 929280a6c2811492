"""What each frame hands the network (paper Sec. 3.2)."""
import pytest
import torch

from lit_symplan.frames import QueryConditioned, Reduced, Translation, World
from lit_symplan.frames.equivariance import random_task


def task():
    return random_task(torch.Generator().manual_seed(0))


def test_reduced_puts_the_endpoints_on_the_first_axis():
    t = task()
    x_f, scene_f, cond = Reduced().to_frame(t["x"], t["scene"], t["start"], t["goal"])
    l = (t["goal"] - t["start"]).norm(dim=-1)
    assert torch.allclose(cond.query[:, 0], l) and cond.obstacle_query is None
    assert torch.allclose(x_f[:, 0], torch.stack([-l / 2, 0 * l, 0 * l], -1), atol=1e-12)
    assert torch.allclose(x_f[:, -1], torch.stack([l / 2, 0 * l, 0 * l], -1), atol=1e-12)
    assert torch.allclose(scene_f.sphere_radii, t["scene"].sphere_radii)     # sizes do not move


def test_from_frame_rotates_back_without_translating():
    """from_frame(v_f) = R^T v_f: the frame's first axis goes back to u = (g - s)/|g - s|, and
    from_frame inverts the frame's own rotation of vectors (x_f differences), with no shift."""
    t = task()
    v_f = torch.randn(2, 64, 3, dtype=torch.float64)
    red = Reduced()
    v = red.from_frame(v_f, t["start"], t["goal"])
    assert torch.allclose(v.norm(dim=-1), v_f.norm(dim=-1))
    e1 = torch.zeros(2, 1, 3, dtype=torch.float64)
    e1[..., 0] = 1
    u = (t["goal"] - t["start"]) / (t["goal"] - t["start"]).norm(dim=-1, keepdim=True)
    assert torch.allclose(red.from_frame(e1, t["start"], t["goal"])[:, 0], u, atol=1e-12)
    x_f, _, _ = red.to_frame(t["x"], t["scene"], t["start"], t["goal"])
    back = red.from_frame(x_f[:, 1:] - x_f[:, :-1], t["start"], t["goal"])
    assert torch.allclose(back, t["x"][:, 1:] - t["x"][:, :-1], atol=1e-12)
    assert torch.allclose(red.from_frame(torch.zeros_like(v_f), t["start"], t["goal"]), torch.zeros_like(v_f))


def test_translation_recentres_only():
    t = task()
    x_f, _, cond = Translation().to_frame(t["x"], t["scene"], t["start"], t["goal"])
    assert torch.allclose(x_f[:, 0] + x_f[:, -1], torch.zeros(2, 3, dtype=torch.float64), atol=1e-12)
    assert torch.allclose(cond.query, t["goal"] - t["start"])
    assert torch.allclose(x_f[:, -1] - x_f[:, 0], t["goal"] - t["start"])      # no rotation


def test_world_and_query_conditioned():
    t = task()
    x_f, scene_f, cond = World().to_frame(t["x"], t["scene"], t["start"], t["goal"])
    assert x_f is t["x"] and scene_f is t["scene"] and cond.query.shape == (2,
                                                                            6) and cond.obstacle_query is None
    _, _, cond = QueryConditioned().to_frame(t["x"], t["scene"], t["start"], t["goal"])
    assert torch.equal(cond.obstacle_query, cond.query)


def test_degenerate_query_is_an_error():
    t = task()
    with pytest.raises(ValueError, match="degenerate query"):
        Reduced().to_frame(t["x"], t["scene"], t["start"], t["start"])


def test_frame_maps_ignore_autocast():
    """Under bf16 autocast the frame maps stay float32 (the network alone is autocast)."""
    t = {k: (v.float() if torch.is_tensor(v) else v) for k, v in task().items()}
    t["scene"] = task()["scene"].to(dtype=torch.float32)
    passthrough = lambda x_f, tt, sc, cond: x_f                       # v_f = x_f, so v = x - m
    m = 0.5 * (t["start"] + t["goal"])
    with torch.autocast("cpu", dtype=torch.bfloat16):
        v = Reduced().evaluate(passthrough, t["x"], t["t"], t["scene"], t["start"], t["goal"])
        x_bf, _, _ = Reduced().to_frame(t["x"], t["scene"], t["start"], t["goal"])   # unguarded
    assert v.dtype == torch.float32
    assert (v - (t["x"] - m[:, None])).abs().max() < 1e-5
    # negative control: the same map called bare under autocast loses precision
    R_x = Reduced().to_frame(t["x"], t["scene"], t["start"], t["goal"])[0]
    assert (x_bf.float() - R_x).abs().max() > 1e-4

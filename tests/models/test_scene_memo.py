"""The obstacle encoding is computed once per sampling call (lit_symplan/scene_memo.py): the samples
are bit-identical to the uncached field's, the encoder really runs once per chunk, and training
(gradients on) never sees the memo."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from lit_symplan import Planner
from lit_symplan.benchmark import make_scene
from lit_symplan.frames import Reduced
from lit_symplan.geometry import Scene
from lit_symplan.models import DilatedTCN, PointNetEncoder, VelocityField
from lit_symplan.scene_memo import memoized_scene_encoding

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
STARTS = np.array([[0.2, -0.1, -0.3], [0.2, -0.1, -0.3]])
GOALS = np.array([[-0.8, 0.6, 0.1], [-0.5, 0.5, 0.2]])
K, STEPS = 3, 4


def cell(name: str) -> Planner:
    torch.manual_seed(0)
    return Planner.from_config(CONFIGS / "cells" / f"{name}.yaml", CONFIGS / "scale" / "tiny.yaml").double()


def with_attention() -> Planner:
    torch.manual_seed(0)
    net = DilatedTCN(channels=16, n_blocks=2, dilations=(1, 2), cond_dim=1, time_dim=16,
                     encoder=PointNetEncoder(16, 16, 2), obstacle_attention=1)
    for a in net.attention.values():                   # leave the zero-initialised identity
        torch.nn.init.normal_(a.out.weight, std=0.3)
    return Planner(VelocityField(Reduced(), net), cell("reduced").objective, "attention").double()


def uncached(planner: Planner, scenes: Scene, s, g, max_rows: int) -> torch.Tensor:
    """The same integration as sample_batch, the field called as written (no memo)."""
    sc = scenes.to_torch(torch.float64)
    rows = torch.arange(len(s)).repeat_interleave(K)
    st, gt = torch.as_tensor(s)[rows], torch.as_tensor(g)[rows]
    gen = torch.Generator().manual_seed(3)
    out = []
    for lo in range(0, rows.numel(), max_rows):
        r = slice(lo, lo + max_rows)
        scene_r = Scene(**{k: getattr(sc, k)[rows[r]] for k in ("sphere_centers", "sphere_radii",
                                                                "box_centers",
                                                                  "box_half_extents", "box_rotations")},
                        sphere_count=sc.sphere_count[rows[r]], box_count=sc.box_count[rows[r]])
        out.append(planner.objective.sample(planner.field, scene_r, st[r], gt[r], steps=STEPS, generator=gen))
    x = torch.cat(out).reshape(len(s), K, 64, 3)
    x[:, :, 0], x[:, :, -1] = torch.as_tensor(s)[:, None], torch.as_tensor(g)[:, None]
    return x


@pytest.mark.parametrize("name", ["reduced", "world", "query_conditioned", "reduced_so2", "reduced_fa",
                                  "attention"])
@pytest.mark.parametrize("max_rows", [6, 4])
def test_memoized_samples_are_bit_identical_in_float64(name, max_rows):
    planner = with_attention() if name == "attention" else cell(name)
    scenes = Scene.stack([make_scene(3), make_scene(1)])
    calls = []
    enc = planner.field.network.encoder
    first = enc.layers[0] if name == "reduced_so2" else enc.mlp      # the encoder's MLP: its cost
    first.register_forward_hook(lambda *a: calls.append(1))
    ref = uncached(planner, scenes, STARTS, GOALS, max_rows)
    assert len(calls) == STEPS * -(-2 * K // max_rows)            # as written: once per step per chunk
    calls.clear()
    x = planner.sample_batch(scenes, STARTS, GOALS, num_samples=K, steps=STEPS,
                             generator=torch.Generator().manual_seed(3), max_rows=max_rows)
    assert x.dtype == torch.float64 and torch.equal(x, ref)
    assert len(calls) == -(-2 * K // max_rows)                    # memoized: once per chunk


def test_bf16_path_hits_the_memo_and_matches_uncached():
    planner = cell("reduced").float()
    calls = []
    planner.field.network.encoder.mlp.register_forward_hook(lambda *a: calls.append(1))
    s0, g0 = STARTS[0].astype(np.float32), GOALS[0].astype(np.float32)
    x = planner.sample(make_scene(3), s0, g0, num_samples=K, steps=STEPS,
                       generator=torch.Generator().manual_seed(3), precision="bf16")
    assert len(calls) == 1                       # scene_f is bit-identical across steps under autocast too
    sc = make_scene(3).to_torch(torch.float32).repeat(K)
    s, g = torch.as_tensor(s0).expand(K, 3), torch.as_tensor(g0).expand(K, 3)

    def field(*a):
        with torch.autocast("cpu", dtype=torch.bfloat16):
            return planner.field(*a)

    ref = planner.objective.sample(field, sc, s, g, steps=STEPS, generator=torch.Generator().manual_seed(3))
    ref[:, 0], ref[:, -1] = s, g
    assert torch.equal(x, ref)


def test_memo_is_off_with_gradients_and_outside_the_context():
    planner = cell("reduced")
    f = planner.field
    B = 4
    sc = make_scene(3).to_torch(torch.float64).repeat(B)
    s, g = torch.as_tensor(STARTS[0]).expand(B, 3), torch.as_tensor(GOALS[0]).expand(B, 3)
    with memoized_scene_encoding(f) as memos:
        for _ in range(2):                       # gradients on (training): every call computes
            f(torch.randn(B, 64, 3, dtype=torch.float64), torch.rand(B, dtype=torch.float64), sc, s, g)
        assert memos["network.encoder"] == {}
        with torch.no_grad():
            a = f.scene_code(sc, s, g)
            b = f.scene_code(sc, s + 0.0, g)                                # equal content, new tensors
            c = f.scene_code(sc, s, g + 1e-3)                               # another query: recomputed
        m = memos["network.encoder"][("forward", (False, None))]
        assert (m.misses, m.hits) == (2, 1) and torch.equal(a, b) and not torch.equal(a, c)
    assert getattr(f.network.encoder, "_scene_memos") is None               # restored


def test_the_frame_and_film_context_are_computed_once_per_call():
    """Within one sampling call the frame's query transform and scene_f, the encoder's code and
    the FiLM projections' query-and-scene part run once; the time part and the trunk every step."""
    planner = cell("reduced")
    f = planner.field
    B, steps = 4, 5
    sc = make_scene(3).to_torch(torch.float64).repeat(B)
    s, g = torch.as_tensor(STARTS[0]).expand(B, 3), torch.as_tensor(GOALS[0]).expand(B, 3)
    with torch.no_grad(), memoized_scene_encoding(f) as memos:
        for k in range(steps):
            f(torch.randn(B, 64, 3, dtype=torch.float64), torch.full((B,), k / steps, dtype=torch.float64),
              sc, s, g)
    off = (False, None)
    frame, net, enc = memos["frame"], memos["network"], memos["network.encoder"]
    for memo in (frame[("scene_in_frame", off)], net[("film_context", off)], enc[("forward", off)]):
        assert (memo.misses, memo.hits) == (1, steps - 1)
    qt = frame[("query_transform", off)]           # read by to_frame and by from_frame's R each step
    assert (qt.misses, qt.hits) == (1, 2 * steps - 1) and len(frame) == 2

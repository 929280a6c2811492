"""The plain trunk's fast forms equal the textbook ops they replace, values and gradients: the
features as rows with channels-last convolutions (``models/rows.py``), GroupNorm's affine folded
into FiLM, and every block's FiLM projection as one product split into its time and
query-and-scene parts; each with a negative control; and a shipped checkpoint samples the same
paths through the textbook trunk (``tcn.textbook_forward``)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from torch import nn

from lit_symplan.benchmark import heldout_problems, make_scene
from lit_symplan.frames import Reduced, World
from lit_symplan.frames.base import Conditioning
from lit_symplan.models import DilatedTCN, PointNetEncoder, VelocityField, tcn
from lit_symplan.models.film import FiLM, fold_norm_film
from lit_symplan.models.rows import conv_rows, group_norm_rows, linear_rows, rows
from lit_symplan.planner import Planner

ROOT = Path(__file__).resolve().parents[2]


def _grads(out, inputs):
    return torch.autograd.grad(out.square().sum(), inputs)


@pytest.mark.parametrize("path", ["im2col", "oneDNN"])
@pytest.mark.parametrize("dilation", [1, 2, 16])
def test_conv_rows_equals_conv1d_values_and_gradients(dilation, path, monkeypatch):
    """Both ways conv_rows runs (im2col for a few rows, oneDNN's kernel for many) are the Conv1d."""
    import lit_symplan.models.rows as rows_module
    monkeypatch.setattr(rows_module, "IM2COL_ROWS", 10 ** 6 if path == "im2col" else 0)
    torch.manual_seed(dilation)
    conv = nn.Conv1d(8, 6, 3, dilation=dilation, padding=dilation)
    h = torch.randn(3, 64, 8, requires_grad=True)                 # rows (B, N, C)
    ref = conv(h.transpose(1, 2))                                 # (B, O, N)
    out = conv_rows(conv, h)                                      # (B, O, 1, N), channels-last
    assert out.shape == (3, 6, 1, 64)
    torch.testing.assert_close(rows(out), ref.transpose(1, 2), rtol=1e-5, atol=1e-5)
    for a, b in zip(_grads(rows(out), [h, conv.weight, conv.bias]),
                    _grads(ref.transpose(1, 2), [h, conv.weight, conv.bias])):
        torch.testing.assert_close(a, b, rtol=1e-4, atol=1e-4)
    # negative control: the same kernel at another dilation is measurably another function
    other = nn.Conv1d(8, 6, 3, dilation=dilation + 1, padding=dilation + 1)
    other.load_state_dict(conv.state_dict())
    assert (rows(conv_rows(other, h)) - ref.transpose(1, 2)).abs().max() > 1e-2


def test_linear_rows_and_group_norm_rows_equal_their_modules():
    torch.manual_seed(0)
    pw, norm = nn.Conv1d(8, 5, 1), nn.GroupNorm(4, 8)
    nn.init.normal_(norm.weight)
    nn.init.normal_(norm.bias)
    h = torch.randn(2, 64, 8)
    torch.testing.assert_close(linear_rows(pw, h), pw(h.transpose(1, 2)).transpose(1, 2),
                               rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(group_norm_rows(norm, h), norm(h.transpose(1, 2)).transpose(1, 2),
                               rtol=1e-5, atol=1e-5)
    # negative control: the same affine over other groups is measurably another norm
    other = nn.GroupNorm(2, 8)
    other.load_state_dict(norm.state_dict())
    assert (group_norm_rows(other, h) - group_norm_rows(norm, h)).abs().max() > 1e-2
    with pytest.raises(ValueError, match="weight takes 8 channels, the rows have 3"):
        linear_rows(pw, torch.randn(2, 64, 3))
    with pytest.raises(ValueError, match="kernel-1"):
        linear_rows(nn.Conv1d(8, 5, 3), h)


@pytest.mark.parametrize("affine", [True, False])
@pytest.mark.parametrize("layout", ["ncw", "channels_last"])
def test_fold_norm_film_equals_norm_then_film(affine, layout):
    torch.manual_seed(1)
    norm, film = nn.GroupNorm(4, 16, affine=affine), FiLM(10, 16)
    if affine:                               # away from the identity affine a fold could hide behind
        nn.init.normal_(norm.weight)
        nn.init.normal_(norm.bias)
    h = torch.randn(5, 16, 64, requires_grad=True)
    z = torch.randn(5, 10)
    ref = film(norm(h), z)
    gamma, beta = film.proj(z).chunk(2, dim=1)
    scale, shift = fold_norm_film(gamma, beta, norm.weight, norm.bias)
    x = h if layout == "ncw" else h.transpose(1, 2).contiguous().transpose(1, 2).unsqueeze(2)
    h_n = F.group_norm(x, 4, None, None, norm.eps)
    per_channel = (5, 16) + (1,) * (x.dim() - 2)
    out = torch.addcmul(shift.view(per_channel), h_n, scale.view(per_channel))
    out = out if layout == "ncw" else out.squeeze(2)
    torch.testing.assert_close(out, ref, rtol=1e-5, atol=1e-5)
    for a, b in zip(_grads(out, [h, film.proj.weight]), _grads(ref, [h, film.proj.weight])):
        torch.testing.assert_close(a, b, rtol=1e-4, atol=1e-4)
    if affine:
        # negative control: folding FiLM's shift without the norm's bias is measurably wrong
        wrong = torch.addcmul(beta[..., None], F.group_norm(h, 4, None, None, norm.eps), scale[..., None])
        assert (wrong - ref).abs().max() > 0.1


def _net(cond_dim=1, **kw):
    torch.manual_seed(0)
    return DilatedTCN(channels=16, n_blocks=3, dilations=(1, 2, 4), cond_dim=cond_dim, time_dim=16,
                      encoder=PointNetEncoder(16, 16, 2), **kw).double()


@pytest.mark.parametrize("frame,kw", [(Reduced(), {}), (World(), {}), (Reduced(), {"local_geometry": True}),
                                      (Reduced(), {"line_offset": True}),
                                      (Reduced(), {"obstacle_attention": 1})])
def test_network_equals_the_textbook_trunk_values_and_gradients(frame, kw, monkeypatch):
    net = _net(frame.cond_dim, **kw)
    for p in net.parameters():                         # away from zero-initialised identities
        nn.init.normal_(p, std=0.3)
    field = VelocityField(frame, net).double()
    B = 4
    sc = make_scene(3).to_torch(torch.float64).repeat(B)
    s = torch.tensor([0.2, -0.1, -0.3], dtype=torch.float64).expand(B, 3)
    g = torch.tensor([-0.8, 0.6, 0.1], dtype=torch.float64).expand(B, 3)
    x = torch.randn(B, 64, 3, dtype=torch.float64)
    t = torch.rand(B, dtype=torch.float64)
    params = [p for p in net.parameters()]

    def run():
        v = field(x, t, sc, s, g)
        return v, _grads(v, params)

    fast, fast_g = run()
    monkeypatch.setattr(tcn, "network_forward", tcn.textbook_forward)
    ref, ref_g = run()
    torch.testing.assert_close(fast, ref, rtol=1e-10, atol=1e-10)
    for a, b in zip(fast_g, ref_g):
        torch.testing.assert_close(a, b, rtol=1e-9, atol=1e-9)
    # negative control: the FiLM split with the wrong columns (time part read as the context's) differs
    td = net.time.embed.dim
    with torch.no_grad():
        w = net.blocks[0].film.proj.weight
        w[:, :td], w[:, td:2 * td] = w[:, td:2 * td].clone(), w[:, :td].clone()
    monkeypatch.setattr(tcn, "network_forward", tcn.textbook_forward)
    swapped, _ = run()
    assert (swapped - ref).abs().max() > 1e-3


def test_block_modulation_is_every_blocks_norm_then_film():
    """(scale, shift) of block i on the normalised features = block i's GroupNorm then FiLM of z."""
    net = _net()
    for b in net.blocks:                       # away from the identity affine a fold could hide behind
        nn.init.normal_(b.norm.weight)
        nn.init.normal_(b.norm.bias)
    B = 5
    t, code = torch.rand(B, dtype=torch.float64), torch.randn(B, 16, dtype=torch.float64)
    cond = Conditioning(torch.rand(B, 1, dtype=torch.float64))
    mod = tcn.block_modulation(net, t, cond, code)                       # (B, n_blocks, 2, C)
    assert mod.shape == (B, 3, 2, 16)
    z = tcn.film_input(net, t, cond, code)
    h = torch.randn(B, 16, 64, dtype=torch.float64)
    h_n = F.group_norm(h, 8, None, None, net.blocks[0].norm.eps)
    for i, b in enumerate(net.blocks):
        got = torch.addcmul(mod[:, i, 1, :, None], h_n, mod[:, i, 0, :, None])
        torch.testing.assert_close(got, b.film(b.norm(h), z), rtol=1e-12, atol=1e-12)
    # negative control: another block's modulation is another function
    assert (torch.addcmul(mod[:, 1, 1, :, None], h_n, mod[:, 1, 0, :, None])
            - net.blocks[0].film(net.blocks[0].norm(h), z)).abs().max() > 1e-2


def test_shipped_checkpoint_samples_as_with_the_textbook_trunk(monkeypatch):
    planner = Planner.from_checkpoint(ROOT / "checkpoints" / "best_cpu.ckpt", precision="32")
    p = heldout_problems()[0]
    scene, s, g = make_scene(p.env_index), np.asarray(p.start), np.asarray(p.goal)

    def sample():
        return planner.sample(scene, s, g, num_samples=4, steps=4, generator=torch.Generator().manual_seed(0))

    shipped = sample()
    monkeypatch.setattr(tcn, "network_forward", tcn.textbook_forward)
    textbook = sample()
    torch.testing.assert_close(shipped, textbook, rtol=0, atol=1e-5)


def test_one_time_for_every_row_embeds_once_and_changes_nothing(monkeypatch):
    """The sampler's t (``objectives.one_time``, a stride-0 view) takes the embed-once path; the field
    equals the one of the same times as an ordinary tensor."""
    from lit_symplan.objectives.base import one_time
    field = VelocityField(Reduced(), _net()).double()
    B = 4
    sc = make_scene(3).to_torch(torch.float64).repeat(B)
    s = torch.tensor([0.2, -0.1, -0.3], dtype=torch.float64).expand(B, 3)
    g = torch.tensor([-0.8, 0.6, 0.1], dtype=torch.float64).expand(B, 3)
    x = torch.randn(B, 64, 3, dtype=torch.float64)
    t = one_time(0.375, B, x)
    assert t.shape == (B,) and t.stride() == (0,)
    rows_embedded = []
    monkeypatch.setattr(field.network.time, "forward",
                        lambda tt, f=field.network.time.forward: rows_embedded.append(len(tt)) or f(tt))
    with torch.no_grad():
        shared = field(x, t, sc, s, g)
        plain = field(x, torch.full((B,), 0.375, dtype=torch.float64), sc, s, g)
    assert rows_embedded == [1, B]
    torch.testing.assert_close(shared, plain, rtol=1e-12, atol=1e-12)

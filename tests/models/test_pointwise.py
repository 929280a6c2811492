"""The trunk's fast forms equal the textbook ops they replace: 1x1 convolutions as batched matmuls
and GroupNorm's affine folded into FiLM; a shipped checkpoint samples as it did with the textbook
trunk."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from torch import nn

from lit_symplan.benchmark import heldout_problems, make_scene
from lit_symplan.models import tcn
from lit_symplan.models.film import FiLM, group_norm_film
from lit_symplan.models.pointwise import PointwiseConv1d, pointwise_conv1d

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("batch", [1, 3, 50])
@pytest.mark.parametrize("bias", [True, False])
def test_pointwise_equals_conv1d_values_and_gradients(batch, bias):
    torch.manual_seed(batch)
    conv = nn.Conv1d(7, 5, 1, bias=bias)
    fast = PointwiseConv1d(7, 5, bias=bias)
    fast.load_state_dict(conv.state_dict())                 # same names and shapes
    x = torch.randn(batch, 7, 64, requires_grad=True)
    x2 = x.detach().clone().requires_grad_(True)
    ref, out = conv(x), fast(x2)
    assert out.shape == ref.shape == (batch, 5, 64)
    torch.testing.assert_close(out, ref, rtol=1e-5, atol=1e-6)
    g = torch.randn_like(ref)
    ref.backward(g)
    out.backward(g)
    torch.testing.assert_close(x2.grad, x.grad, rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(fast.weight.grad, conv.weight.grad, rtol=1e-5, atol=1e-5)
    if bias:
        torch.testing.assert_close(fast.bias.grad, conv.bias.grad, rtol=1e-5, atol=1e-5)


def test_pointwise_state_dict_is_a_conv1d_state_dict():
    fast, conv = PointwiseConv1d(4, 6), nn.Conv1d(4, 6, 1)
    assert {k: v.shape for k, v in fast.state_dict().items()} == \
        {k: v.shape for k, v in conv.state_dict().items()}


def test_pointwise_mixes_channels_not_waypoints():
    """Negative control: moving one waypoint changes only that waypoint's output."""
    torch.manual_seed(0)
    fast = PointwiseConv1d(3, 4)
    x = torch.randn(2, 3, 64)
    y = x.clone()
    y[:, :, 10] += 1.0
    d = (fast(y) - fast(x)).abs().amax(dim=(0, 1))
    assert d[10] > 1e-3 and torch.all(torch.cat([d[:10], d[11:]]) == 0)


def test_pointwise_channel_mismatch_is_a_one_line_error():
    with pytest.raises(ValueError, match="weight takes 4 channels, x has 3"):
        pointwise_conv1d(torch.randn(2, 3, 8), torch.randn(5, 4, 1))


def test_pointwise_autocasts_like_the_convolution():
    fast = PointwiseConv1d(8, 8)
    conv = nn.Conv1d(8, 8, 1)
    conv.load_state_dict(fast.state_dict())
    x = torch.randn(3, 8, 16)
    with torch.autocast("cpu", dtype=torch.bfloat16):
        a, b = fast(x), conv(x)
    assert a.dtype == b.dtype == torch.bfloat16
    torch.testing.assert_close(a.float(), b.float(), rtol=2e-2, atol=2e-2)


@pytest.mark.parametrize("affine", [True, False])
def test_group_norm_film_equals_norm_then_film(affine):
    torch.manual_seed(1)
    norm, film = nn.GroupNorm(4, 16, affine=affine), FiLM(10, 16)
    if affine:                               # away from the identity affine a fold could hide behind
        nn.init.normal_(norm.weight)
        nn.init.normal_(norm.bias)
    h = torch.randn(5, 16, 64, requires_grad=True)
    z = torch.randn(5, 10)
    ref = film(norm(h), z)
    out = group_norm_film(norm, film, h, z)
    torch.testing.assert_close(out, ref, rtol=1e-5, atol=1e-5)
    g_ref = torch.autograd.grad(ref.sum(), [h, film.proj.weight])
    g_out = torch.autograd.grad(out.sum(), [h, film.proj.weight])
    for a, b in zip(g_out, g_ref):
        torch.testing.assert_close(a, b, rtol=1e-4, atol=1e-4)
    if affine:
        # negative control: folding FiLM's shift without the norm's bias is measurably wrong
        gamma, beta = film.proj(z).unsqueeze(-1).chunk(2, dim=1)
        h_n = F.group_norm(h, 4, None, None, norm.eps)
        wrong = torch.addcmul(beta, h_n, norm.weight[:, None] * (1 + gamma))
        assert (wrong - ref).abs().max() > 0.1


def _block_as_written(self, x, z):
    return x + self.out(self.act(self.film(self.norm(self.conv(x)), z)))


def test_shipped_checkpoint_samples_as_with_the_textbook_trunk(monkeypatch):
    from lit_symplan.planner import Planner
    planner = Planner.from_checkpoint(ROOT / "checkpoints" / "best_cpu.ckpt", precision="32")
    p = heldout_problems()[0]
    scene, s, g = make_scene(p.env_index), np.asarray(p.start), np.asarray(p.goal)

    def sample():
        return planner.sample(scene, s, g, num_samples=4, steps=4, generator=torch.Generator().manual_seed(0))

    shipped = sample()
    monkeypatch.setattr(PointwiseConv1d, "forward", nn.Conv1d.forward)
    monkeypatch.setattr(tcn.ResidualBlock, "forward", _block_as_written)
    textbook = sample()
    torch.testing.assert_close(shipped, textbook, rtol=0, atol=1e-5)

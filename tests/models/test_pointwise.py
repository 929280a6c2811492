"""``PointwiseConv1d`` (the SO(2) trunk's 1x1 convolutions as batched matmuls) equals the
``nn.Conv1d`` it replaces, values and gradients; the plain trunk's forms are in test_trunk_rows.py."""
from __future__ import annotations

import pytest
import torch
from torch import nn

from lit_symplan.models.pointwise import PointwiseConv1d, pointwise_conv1d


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

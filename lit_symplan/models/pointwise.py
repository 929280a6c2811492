"""Pointwise (kernel-1) convolutions over waypoints as batched matrix products.

A 1x1 ``Conv1d`` on (B, C, N) is the matrix product W (O, C) @ x_b (C, N) for every b. oneDNN's
convolution runs it well at a handful of rows, but on CPUs without its preferred blocked layout
(measured on an AVX2 EPYC, BENCHMARKS.md "The trunk's pointwise convolutions") it falls to a
few GFLOP/s from about 40 rows on, while ``torch.baddbmm`` on the same NCW tensors stays near the
BLAS rate. The dilated kernel-3 convolutions stay with oneDNN: there it is as fast as any
matmul rewrite we tried.

``PointwiseConv1d`` is an ``nn.Conv1d(in, out, 1)`` (same parameters, names and shapes, so every
checkpoint loads unchanged) whose forward is ``pointwise_conv1d``. The SO(2) trunk, which works on
(B, C, N), uses it; the plain trunk works on rows (B, N, C), where a 1x1 convolution is one matrix
product over all rows (``rows.linear_rows``).
"""
from __future__ import annotations

import torch
from torch import nn


def pointwise_conv1d(x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor | None = None) -> torch.Tensor:
    """(B, C, N), weight (O, C) or (O, C, 1), bias (O,) -> (B, O, N) = W x_b + bias.

    Under bf16 autocast it runs in bf16 like the convolution it replaces (baddbmm and bmm are
    on autocast's lower-precision list); a residual stream added outside keeps its fp32."""
    w = weight.reshape(weight.shape[0], -1)
    if w.shape[1] != x.shape[1]:
        raise ValueError(f"pointwise_conv1d: weight takes {w.shape[1]} channels, x has {x.shape[1]}")
    B, N = x.shape[0], x.shape[-1]
    wb = w.expand(B, *w.shape)
    if bias is None:
        return torch.bmm(wb, x)
    return torch.baddbmm(bias[:, None].expand(B, w.shape[0], N), wb, x)


class PointwiseConv1d(nn.Conv1d):
    """``nn.Conv1d(in_channels, out_channels, 1)`` computed by ``pointwise_conv1d``."""

    def __init__(self, in_channels: int, out_channels: int, bias: bool = True):
        super().__init__(in_channels, out_channels, 1, bias=bias)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return pointwise_conv1d(x, self.weight, self.bias)

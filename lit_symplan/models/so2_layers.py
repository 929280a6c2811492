"""Layers equivariant to the roll R_1(theta), the SO(2) left in the reduced frame.

A frame vector p = (a, y, z) splits into an invariant part a (frequency 0) and a rotating part
w = y + i z (frequency 1): R_1(theta) acts as w -> e^{i theta} w and fixes a. Features come in
the same two kinds: invariant channels ``inv`` (B, C0, N), real, and rotating channels
``rot`` (B, 2, C1, N) holding (Re, Im). The maps below commute with w -> e^{i theta} w:

  * complex-linear maps (ComplexConv1d, ComplexLinear): sum_j W_j e^{i theta} w_j =
    e^{i theta} sum_j W_j w_j, for complex weights W (SO(2) is abelian); no biases on ``rot``;
  * real per-channel scales of ``rot`` computed from invariants (FiLM scales, sigmoid gates);
  * magnitudes |w| (smoothed: sqrt(|w|^2 + eps)), which are invariant, feeding ``inv``;
  * ``RotNorm``: w / rms(w), rms over channels and waypoints.
Biases and FiLM shifts act on invariant channels only.
"""
from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from .pointwise import pointwise_conv1d

EPS = 1e-6


def magnitude(rot: torch.Tensor) -> torch.Tensor:
    """(B, 2, C, ...) -> (B, C, ...) smoothed |w| = sqrt(Re^2 + Im^2 + eps)."""
    return torch.sqrt(rot[:, 0] ** 2 + rot[:, 1] ** 2 + EPS)


class ComplexConv1d(nn.Module):
    """Complex 1D convolution over waypoints, (B, 2, Cin, N) -> (B, 2, Cout, N), no bias.

    One real conv with the block weight [[Wr, -Wi], [Wi, Wr]] on [Re; Im]."""

    def __init__(self, in_channels: int, out_channels: int, kernel_size: int = 1, dilation: int = 1):
        super().__init__()
        self.cout, self.dilation = out_channels, dilation
        self.padding = dilation * (kernel_size - 1) // 2
        bound = 1 / math.sqrt(2 * in_channels * kernel_size)
        self.weight_re = nn.Parameter(torch.empty(out_channels, in_channels, kernel_size).uniform_(-bound,
                                                                                                   bound))
        self.weight_im = nn.Parameter(torch.empty(out_channels, in_channels, kernel_size).uniform_(-bound,
                                                                                                   bound))

    def forward(self, rot: torch.Tensor) -> torch.Tensor:
        B, _, C, N = rot.shape
        W = torch.cat([torch.cat([self.weight_re, -self.weight_im], 1),
                       torch.cat([self.weight_im, self.weight_re], 1)], 0)    # (2Cout, 2Cin, k)
        x = rot.reshape(B, 2 * C, N)
        out = pointwise_conv1d(x, W) if W.shape[-1] == 1 else \
            F.conv1d(x, W, padding=self.padding, dilation=self.dilation)
        return out.reshape(B, 2, self.cout, N)


class ComplexLinear(nn.Module):
    """Complex linear map on (B, 2, Cin) or (B, O, 2, Cin) -> same with Cout, no bias."""

    def __init__(self, in_features: int, out_features: int):
        super().__init__()
        bound = 1 / math.sqrt(2 * in_features)
        self.weight_re = nn.Parameter(torch.empty(out_features, in_features).uniform_(-bound, bound))
        self.weight_im = nn.Parameter(torch.empty(out_features, in_features).uniform_(-bound, bound))

    def forward(self, rot: torch.Tensor) -> torch.Tensor:
        # one matmul: [Re | Im] @ [[Wr, Wi], [-Wi, Wr]]^T-blocks = [Re Wr^T - Im Wi^T | Re Wi^T + Im Wr^T]
        W = torch.cat([torch.cat([self.weight_re, -self.weight_im], 1),
                       torch.cat([self.weight_im, self.weight_re], 1)], 0)      # (2Cout, 2Cin)
        out = rot.flatten(-2) @ W.T                                             # (..., 2Cout)
        return out.unflatten(-1, (2, W.shape[0] // 2))


class RotNorm(nn.Module):
    """w / rms(w) with a learnable real scale per channel: (B, 2, C, N) -> same."""

    def __init__(self, channels: int):
        super().__init__()
        self.scale = nn.Parameter(torch.ones(channels))

    def forward(self, rot: torch.Tensor) -> torch.Tensor:
        rms = torch.sqrt((rot ** 2).sum(1).mean(dim=(1, 2), keepdim=True) + EPS)   # (B, 1, 1)
        return rot / rms[:, None] * self.scale[None, None, :, None]


class SO2FiLM(nn.Module):
    """FiLM by an invariant code z and a rotating code zr (B, 2, Kr):

        inv <- (1 + g0(z)) inv + b0(z),   rot <- (1 + g1(z)) rot + W zr
    the rotating shift W zr turns with the scene, so it is equivariant too."""

    def __init__(self, z_dim: int, inv_channels: int, rot_channels: int, zr_dim: int):
        super().__init__()
        self.c0, self.c1 = inv_channels, rot_channels
        self.proj = nn.Linear(z_dim, 2 * inv_channels + rot_channels)
        self.shift = ComplexLinear(zr_dim, rot_channels) if zr_dim else None

    def forward(self, inv, rot, z, zr):
        g0, b0, g1 = self.proj(z).split([self.c0, self.c0, self.c1], -1)
        inv = (1 + g0[..., None]) * inv + b0[..., None]
        rot = (1 + g1[:, None, :, None]) * rot
        if self.shift is not None:
            rot = rot + self.shift(zr)[..., None]                               # (B, 2, C1, 1)
        return inv, rot

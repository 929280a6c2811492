"""Layers equivariant to rotations Q in SO(3) of the whole problem (the world-frame backbone).

Features come in two kinds: scalar channels ``sca`` (B, C0, N), invariant, and vector channels
``vec`` (B, 3, C1, N), each channel a 3-vector that turns as v -> Q v. The maps below commute
with v -> Q v:

  * real channel-mixing maps applied to each Cartesian component alike (``VectorConv1d``,
    ``VectorLinear``): sum_j W_j Q v_j = Q sum_j W_j v_j; no biases on vectors (a bias would be a
    fixed direction);
  * real per-channel scales of vectors computed from scalars (FiLM scales, sigmoid gates);
  * norms |v| (smoothed: sqrt(|v|^2 + eps)), which are invariant, feeding the scalars;
  * ``VectorNorm``: v / rms(v), rms over channels and waypoints.
They are the SO(3) analogue of ``so2_layers`` (where the commuting maps are complex-linear);
mirrored problems are covered too (these maps commute with every orthogonal Q).
"""
from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

EPS = 1e-6


def vector_norm(vec: torch.Tensor, dim: int = 1) -> torch.Tensor:
    """Smoothed |v| = sqrt(v_x^2 + v_y^2 + v_z^2 + eps) over the Cartesian axis ``dim``."""
    return torch.sqrt((vec ** 2).sum(dim) + EPS)


class VectorConv1d(nn.Module):
    """Real 1D convolution over waypoints of vector channels, (B, 3, Cin, N) -> (B, 3, Cout, N), no bias."""

    def __init__(self, in_channels: int, out_channels: int, kernel_size: int = 1, dilation: int = 1):
        super().__init__()
        self.cout, self.dilation = out_channels, dilation
        self.padding = dilation * (kernel_size - 1) // 2
        bound = 1 / math.sqrt(in_channels * kernel_size)
        w = torch.empty(out_channels, in_channels, kernel_size).uniform_(-bound, bound)
        self.weight = nn.Parameter(w)

    def forward(self, vec: torch.Tensor) -> torch.Tensor:
        B, _, C, N = vec.shape
        out = F.conv1d(vec.reshape(B * 3, C, N), self.weight, padding=self.padding, dilation=self.dilation)
        return out.reshape(B, 3, self.cout, N)


class VectorLinear(nn.Module):
    """Real channel mixing of vectors, (..., 3, Cin) -> (..., 3, Cout), no bias."""

    def __init__(self, in_features: int, out_features: int):
        super().__init__()
        bound = 1 / math.sqrt(in_features)
        self.weight = nn.Parameter(torch.empty(out_features, in_features).uniform_(-bound, bound))

    def forward(self, vec: torch.Tensor) -> torch.Tensor:
        return vec @ self.weight.T


class VectorNorm(nn.Module):
    """v / rms(v) with a learnable real scale per channel: (B, 3, C, N) -> same."""

    def __init__(self, channels: int):
        super().__init__()
        self.scale = nn.Parameter(torch.ones(channels))

    def forward(self, vec: torch.Tensor) -> torch.Tensor:
        rms = torch.sqrt((vec ** 2).sum(1).mean(dim=(1, 2), keepdim=True) + EPS)   # (B, 1, 1)
        return vec / rms[:, None] * self.scale[None, None, :, None]


class SO3FiLM(nn.Module):
    """FiLM by an invariant code z (B, z_dim) and a vector code zv (B, 3, Kv):

        sca <- (1 + g0(z)) sca + b0(z),   vec <- (1 + g1(z)) vec + W zv
    the vector shift W zv turns with the problem, so it is equivariant too."""

    def __init__(self, z_dim: int, scalar_channels: int, vector_channels: int, zv_dim: int):
        super().__init__()
        self.c0, self.c1 = scalar_channels, vector_channels
        self.proj = nn.Linear(z_dim, 2 * scalar_channels + vector_channels)
        self.shift = VectorLinear(zv_dim, vector_channels) if zv_dim else None

    def forward(self, sca, vec, z, zv):
        g0, b0, g1 = self.proj(z).split([self.c0, self.c0, self.c1], -1)
        sca = (1 + g0[..., None]) * sca + b0[..., None]
        vec = (1 + g1[:, None, :, None]) * vec
        if self.shift is not None:
            vec = vec + self.shift(zv)[..., None]                                 # (B, 3, C1, 1)
        return sca, vec

"""Sinusoidal embedding of the flow time t in [0, 1] (Transformer / DDPM style).

    e(t) = [sin(w_j * s t), cos(w_j * s t)]_j,  w_j = max_period^(-j / (dim/2)),  s = 1000
so the slowest pair turns by under a radian over t in [0,1] and the fastest by 1000.
"""
from __future__ import annotations

import math

import torch
from torch import nn


class SinusoidalTimeEmbedding(nn.Module):
    def __init__(self, dim: int = 128, scale: float = 1000.0, max_period: float = 10000.0):
        super().__init__()
        if dim < 2 or dim % 2:
            raise ValueError(f"time embedding dim must be even and >= 2, got {dim}")
        self.dim, self.scale = dim, float(scale)
        half = dim // 2
        self.register_buffer("freqs", torch.exp(-math.log(max_period) * torch.arange(half) / half),
                             persistent=False)

    def forward(self, t: torch.Tensor) -> torch.Tensor:
        """t (B,) -> (B, dim)."""
        a = self.scale * t[:, None].to(self.freqs.dtype) * self.freqs[None, :]
        return torch.cat([a.sin(), a.cos()], -1).to(t.dtype)


class TimeMLP(nn.Module):
    """Sinusoidal embedding followed by Linear-SiLU-Linear: t (B,) -> (B, dim)."""

    def __init__(self, dim: int = 128):
        super().__init__()
        self.embed = SinusoidalTimeEmbedding(dim)
        self.mlp = nn.Sequential(nn.Linear(dim, dim), nn.SiLU(), nn.Linear(dim, dim))

    def forward(self, t: torch.Tensor) -> torch.Tensor:
        return self.mlp(self.embed(t))

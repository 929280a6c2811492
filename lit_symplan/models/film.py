"""FiLM (Perez et al. 2018): a per-channel affine map of features chosen by a conditioning z.

    h' = (1 + gamma(z)) * h + beta(z),   [gamma, beta] = W z + b
The same (gamma, beta) is applied to every one of the 64 waypoints (paper Sec. 4.1).
"""
from __future__ import annotations

import torch
from torch import nn


class FiLM(nn.Module):
    def __init__(self, cond_dim: int, channels: int):
        super().__init__()
        self.channels = channels
        self.proj = nn.Linear(cond_dim, 2 * channels)

    def forward(self, h: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        """h (B, C, N), z (B, cond_dim) -> (B, C, N)."""
        gamma, beta = self.proj(z).unsqueeze(-1).chunk(2, dim=1)        # (B, C, 1) each
        return (1 + gamma) * h + beta

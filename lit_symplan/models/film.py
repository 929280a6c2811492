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


def fold_norm_film(gamma: torch.Tensor, beta: torch.Tensor, weight: torch.Tensor | None = None,
                   bias: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """FiLM (gamma, beta) after a norm's per-channel affine (weight, bias; None: no affine) as one
    per-channel (scale, shift) on the normalised features h_n: (1 + gamma) * (w * h_n + b) + beta
    = h_n * [w (1 + gamma)] + [b (1 + gamma) + beta]. Any leading dims (e.g. (B, n_blocks, C) for
    every block at once); the scale and shift are formed on these small tensors, so the features
    are passed over once (``addcmul``) instead of by the affine, FiLM's product and FiLM's sum."""
    g1 = 1 + gamma
    if weight is None:
        return g1, beta
    return g1 * weight, torch.addcmul(beta, g1, bias)

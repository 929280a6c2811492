"""FiLM (Perez et al. 2018): a per-channel affine map of features chosen by a conditioning z.

    h' = (1 + gamma(z)) * h + beta(z),   [gamma, beta] = W z + b
The same (gamma, beta) is applied to every one of the 64 waypoints (paper Sec. 4.1).
"""
from __future__ import annotations

import torch
import torch.nn.functional as F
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


def group_norm_film(norm: nn.GroupNorm, film: FiLM, h: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
    """``film(norm(h), z)`` with the GroupNorm's affine folded into FiLM's: one pass over h.

    (1 + gamma) * (w * h_n + b) + beta = h_n * [w (1 + gamma)] + [b (1 + gamma) + beta], with h_n
    the normalised h, so the per-channel (B, C, 1) scale and shift are formed first and applied
    once (``addcmul``) instead of the norm's affine, FiLM's product and FiLM's sum each passing
    over the (B, C, N) features."""
    gamma, beta = film.proj(z).unsqueeze(-1).chunk(2, dim=1)             # (B, C, 1) each
    h_n = F.group_norm(h, norm.num_groups, None, None, norm.eps)
    g1 = 1 + gamma
    if norm.affine:
        return torch.addcmul(norm.bias[:, None] * g1 + beta, h_n, norm.weight[:, None] * g1)
    return torch.addcmul(beta, h_n, g1)

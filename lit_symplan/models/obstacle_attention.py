"""Obstacle tokens that each waypoint attends to (a representation probe; off in the paper's cells).

The paper's trunk sees the scene only as one max-pooled code, FiLM-ed identically into every
waypoint, so a waypoint that must learn "is an obstacle near me" has to decode positions from
that code. Here each obstacle stays a token (the encoder's per-obstacle features, before the
pool), and after a residual block every waypoint reads them by cross-attention:

    q_i = W_q GroupNorm(h)_i,  k_o = W_k e_o,  v_o = W_v e_o,   h_i <- h_i + W_o softmax(q_i k^T / sqrt(d)) v

Padded obstacles are masked out, so padding and obstacle order change nothing; a scene with no
obstacle reads zero. Tokens live in the frame the network sees, so this adds no symmetry and
removes none: frame-level equivariance is unchanged.
"""
from __future__ import annotations

import torch
from torch import nn

from .rows import group_norm_rows, linear_rows


class ObstacleCrossAttention(nn.Module):
    def __init__(self, channels: int, token_dim: int, heads: int = 4, groups: int = 8):
        super().__init__()
        if channels % heads:
            raise ValueError(f"channels={channels} must be divisible by heads={heads}")
        self.heads = heads
        self.norm = nn.GroupNorm(groups, channels)
        self.q = nn.Conv1d(channels, channels, 1)
        self.kv = nn.Linear(token_dim, 2 * channels)
        self.out = nn.Conv1d(channels, channels, 1)
        nn.init.zeros_(self.out.weight)          # starts as the identity: the plain trunk
        nn.init.zeros_(self.out.bias)

    def forward(self, h: torch.Tensor, tokens: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """Rows h (B, N, C), tokens (B, O, token_dim), mask (B, O) bool -> rows (B, N, C)."""
        B, N, C = h.shape
        d = C // self.heads
        q = linear_rows(self.q, group_norm_rows(self.norm, h)).view(B, N, self.heads, d).transpose(1, 2)
        k, v = self.kv(tokens).view(B, -1, 2, self.heads, d).permute(2, 0, 3, 1, 4)  # (B, H, O, d) each
        q, k, v = (t.to(h.dtype) for t in (q, k, v))                               # q (B, H, N, d)
        any_obstacle = mask.any(1)
        # a scene with no real obstacle would softmax over nothing: give it one dummy key, zeroed below
        safe = mask | ~any_obstacle[:, None]
        # written out: on this CPU, scaled_dot_product_attention with a mask was about 3x slower
        scores = (q @ k.transpose(-1, -2)) * d ** -0.5                              # (B, H, N, O)
        scores = scores.masked_fill(~safe[:, None, None, :], torch.finfo(scores.dtype).min)
        a = scores.softmax(-1) @ v                                                   # (B, H, N, d)
        a = a * any_obstacle[:, None, None, None].to(a.dtype)
        return h + linear_rows(self.out, a.transpose(1, 2).reshape(B, N, C))

"""PointNet-style obstacle encoder (Qi et al. 2017; paper Sec. 4.1).

Every obstacle becomes one typed feature vector (18 numbers, in the frame the network sees):

    sphere: [c (3), r (1), 0 (3), 0 (9), 1, 0]
    box:    [c (3), 0 (1), h (3), R_box row-major (9), 0, 1]     columns of R_box = box axes

A shared MLP maps each to ``hidden`` and then ``out_dim`` channels, and a masked max-pool over
all obstacles gives one code (B, out_dim), applied identically to every waypoint by FiLM.
Padded obstacles (beyond ``sphere_count`` / ``box_count``) are excluded from the pool, so any
number of obstacles is accepted and padding changes nothing. A box's axes carry a sign and
order ambiguity (the same box has 24 rotation matrices); the network sees the matrix as given.

``query_dim > 0`` (the query_conditioned control) appends the raw query to every obstacle's
features before the MLP; its parameter cost is ``query_overhead`` = query_dim * hidden.
"""
from __future__ import annotations

import torch
from torch import nn

from ..geometry.scene import Scene
from ..scene_memo import scene_memoized

OBSTACLE_FEATURES = 18


def obstacle_features(scene: Scene) -> tuple[torch.Tensor, torch.Tensor]:
    """scene batched over B (torch) -> features (B, S + K, 18), mask (B, S + K) bool."""
    if not scene.is_batched:
        raise ValueError("obstacle_features takes a scene batched over B")
    c_s, r_s = scene.sphere_centers, scene.sphere_radii
    c_b, h_b, R_b = scene.box_centers, scene.box_half_extents, scene.box_rotations
    B, S, K = r_s.shape[0], r_s.shape[-1], h_b.shape[-2]
    zs = c_s.new_zeros(B, S, 12)
    one_s = c_s.new_zeros(B, S, 2)
    one_s[..., 0] = 1
    f_s = torch.cat([c_s, r_s[..., None], zs, one_s], -1)
    one_b = c_b.new_zeros(B, K, 2)
    one_b[..., 1] = 1
    f_b = torch.cat([c_b, c_b.new_zeros(B, K, 1), h_b, R_b.reshape(B, K, 9), one_b], -1)
    m_s = scene.sphere_mask
    m_b = scene.box_mask
    m_s = torch.ones(B, S, dtype=torch.bool, device=c_s.device) if m_s is None else m_s.to(c_s.device)
    m_b = torch.ones(B, K, dtype=torch.bool, device=c_b.device) if m_b is None else m_b.to(c_b.device)
    return torch.cat([f_s, f_b], 1), torch.cat([m_s, m_b], 1)


def masked_max(h: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """h (B, O, C), mask (B, O) -> (B, C) max over real entries; 0 where a row has none (also
    when O = 0: an empty scene has a code like any other, and its straight line can be planned)."""
    if h.shape[1] == 0:
        return h.new_zeros(h.shape[0], h.shape[2])
    neg = torch.finfo(h.dtype).min
    out = h.masked_fill(~mask[..., None], neg).amax(1)
    return torch.where(mask.any(1, keepdim=True), out, torch.zeros_like(out))


class PointNetEncoder(nn.Module):
    def __init__(self, hidden: int = 256, out_dim: int = 128, n_layers: int = 3, query_dim: int = 0):
        super().__init__()
        if n_layers < 1:
            raise ValueError(f"PointNetEncoder needs n_layers >= 1, got {n_layers}")
        if query_dim < 0:
            raise ValueError(f"query_dim must be >= 0, got {query_dim}")
        self.hidden, self.out_dim, self.query_dim = hidden, out_dim, query_dim
        dims = [OBSTACLE_FEATURES + query_dim] + [hidden] * (n_layers - 1) + [out_dim]
        layers: list[nn.Module] = []
        for i in range(n_layers):
            layers.append(nn.Linear(dims[i], dims[i + 1]))
            if i < n_layers - 1:
                layers.append(nn.SiLU())
        self.mlp = nn.Sequential(*layers)

    @property
    def query_overhead(self) -> int:
        """Parameters spent on the appended query: its columns of the first layer."""
        return self.query_dim * self.mlp[0].out_features

    @scene_memoized
    def forward(self, scene_f: Scene, obstacle_query: torch.Tensor | None = None) -> torch.Tensor:
        """scene_f batched over B, obstacle_query (B, query_dim) or None -> code (B, out_dim)."""
        return masked_max(*self.tokens(scene_f, obstacle_query))

    @scene_memoized
    def tokens(self, scene_f: Scene, obstacle_query: torch.Tensor | None = None):
        """Per-obstacle features before the pool: (B, S + K, out_dim) and the real-obstacle mask."""
        f, mask = obstacle_features(scene_f)
        if self.query_dim:
            if obstacle_query is None or obstacle_query.shape[-1] != self.query_dim:
                got = None if obstacle_query is None else tuple(obstacle_query.shape)
                raise ValueError(f"encoder has query_dim={self.query_dim} but got obstacle query {got}")
            f = torch.cat([f, obstacle_query[:, None, :].expand(-1, f.shape[1], -1).to(f)], -1)
        elif obstacle_query is not None:
            raise ValueError("encoder has query_dim=0 but the frame supplies an obstacle query; "
                             f"set query_dim={obstacle_query.shape[-1]}")
        return self.mlp(f), mask

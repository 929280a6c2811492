"""The SO(2)-equivariant trunk for the reduced frame (the weight mechanism, paper Sec. 3.4).

Same layout and call as ``DilatedTCN`` (dilated residual blocks, FiLM, time embedding, one
obstacle code) but every map commutes with the roll R_1(theta) (see ``so2_layers``), so

    net(R_1 x_f, t, R_1 O_f, l) = R_1 net(x_f, t, O_f, l)     for every theta,

exactly at initialisation and throughout training; with the reduced frame the world field is
then SE(3)-equivariant (Proposition 1). ``channels`` real numbers per waypoint are split into
C0 = channels/2 invariant channels and C1 = channels/4 rotating (complex) ones.

Inputs per waypoint: invariant (a, |w|, tau [, d, grad_a d]) and rotating (w [, grad_w d]),
for a frame point (a, y, z), w = y + i z. Each block:

    a' = GN(Conv_dil([inv, |rot|])),  b' = RotNorm(CConv_dil(rot)),  FiLM(z, zr),
    a' = SiLU(a'),  b' = b' * sigmoid(Conv1x1(a')),
    inv += Conv1x1([a', |b'|]),  rot += CConv1x1(b')
Output: v_f = (head_inv(inv), head_rot(rot)) as (axial, y, z). The conditioning must be
roll-invariant (the reduced frame's l); the encoder is ``SO2PointNetEncoder``.
"""
from __future__ import annotations

from typing import Sequence

import torch
from torch import nn

from ..frames.base import Conditioning
from ..geometry.scene import Scene
from ..geometry.spaces import Euclidean3, StateSpace
from .embeddings import TimeMLP
from .local_geometry import local_geometry_features
from .pointwise import PointwiseConv1d
from .so2_layers import ComplexConv1d, RotNorm, SO2FiLM, magnitude
from .so2_pointnet import SO2PointNetEncoder
from .tcn import dilation_schedule, film_input, waypoint_index


class SO2ResidualBlock(nn.Module):
    def __init__(self, c0: int, c1: int, z_dim: int, zr_dim: int, dilation: int, kernel_size: int,
                 groups: int):
        super().__init__()
        pad = dilation * (kernel_size - 1) // 2
        self.conv0 = nn.Conv1d(c0 + c1, c0, kernel_size, dilation=dilation, padding=pad)
        self.conv1 = ComplexConv1d(c1, c1, kernel_size, dilation)
        self.norm0 = nn.GroupNorm(groups, c0)
        self.norm1 = RotNorm(c1)
        self.film = SO2FiLM(z_dim, c0, c1, zr_dim)
        self.act = nn.SiLU()
        self.gate = PointwiseConv1d(c0, c1)
        self.out0 = PointwiseConv1d(c0 + c1, c0)
        self.out1 = ComplexConv1d(c1, c1, 1)

    def forward(self, inv, rot, z, zr):
        a = self.norm0(self.conv0(torch.cat([inv, magnitude(rot)], 1)))   # (B, C0, N)
        b = self.norm1(self.conv1(rot))                                    # (B, 2, C1, N)
        a, b = self.film(a, b, z, zr)
        a = self.act(a)
        b = b * torch.sigmoid(self.gate(a))[:, None]
        return inv + self.out0(torch.cat([a, magnitude(b)], 1)), rot + self.out1(b)


class SO2EquivariantTCN(nn.Module):
    def __init__(self, channels: int = 176, n_blocks: int = 8,
                 dilations: Sequence[int] = (1, 2, 4, 8, 16, 32), cond_dim: int = 1,
                 time_dim: int = 116, local_geometry: bool = False,
                 encoder: SO2PointNetEncoder | None = None, kernel_size: int = 3, groups: int = 8,
                 state_features: int = 3, velocity_dim: int = 3, space: StateSpace | None = None):
        super().__init__()
        if space is not None and not isinstance(space, Euclidean3):
            raise ValueError(f"SO2EquivariantTCN is built for the point mass (Euclidean3), "
                             f"got space {space!r}")
        if (state_features, velocity_dim) != (3, 3):
            raise ValueError("SO2EquivariantTCN is built for the point mass (state_features 3, velocity_dim "
                             "3), "
                             f"got {state_features}, {velocity_dim}")
        self.state_features, self.velocity_dim = 3, 3
        if channels % 4:
            raise ValueError(f"SO2EquivariantTCN splits channels into C/2 invariant + C/4 complex: "
                             f"channels must be divisible by 4, got {channels}")
        c0, c1 = channels // 2, channels // 4
        if c0 % groups:
            raise ValueError(f"invariant channels {c0} (= channels/2) must be divisible by groups={groups}")
        if kernel_size % 2 != 1:
            raise ValueError(f"kernel_size must be odd, got {kernel_size}")
        self.channels, self.n_blocks, self.cond_dim = channels, n_blocks, cond_dim
        self.c0, self.c1 = c0, c1
        self.local_geometry = bool(local_geometry)
        self.encoder = SO2PointNetEncoder() if encoder is None else encoder
        if not isinstance(self.encoder, SO2PointNetEncoder):
            raise ValueError("SO2EquivariantTCN needs an SO2PointNetEncoder, got "
                             f"{type(self.encoder).__name__}")
        self.time = TimeMLP(time_dim)
        self.query = nn.Sequential(nn.Linear(cond_dim, time_dim), nn.SiLU(), nn.Linear(time_dim, time_dim)) \
            if cond_dim else None
        z_dim = time_dim * (2 if cond_dim else 1) + self.encoder.out_dim
        self.z_act = nn.SiLU()
        n_inv, n_rot = (5, 2) if self.local_geometry else (3, 1)
        self.inp0 = PointwiseConv1d(n_inv, c0)
        self.inp1 = ComplexConv1d(n_rot, c1, 1)
        self.blocks = nn.ModuleList(SO2ResidualBlock(c0, c1, z_dim, self.encoder.rot_dim, d, kernel_size,
                                                     groups)
                                    for d in dilation_schedule(n_blocks, dilations))
        self.head0 = nn.Sequential(nn.GroupNorm(groups, c0), nn.SiLU(), PointwiseConv1d(c0, 1))
        self.head_norm = RotNorm(c1)
        self.head1 = ComplexConv1d(c1, 1, 1)

    def encode(self, scene_f: Scene, cond: Conditioning) -> torch.Tensor:
        """The invariant pooled obstacle code (B, out_dim)."""
        return self.encoder(scene_f, cond.obstacle_query)[0]

    def forward(self, x_f: torch.Tensor, t: torch.Tensor, scene_f: Scene, cond: Conditioning) -> torch.Tensor:
        """x_f (B, N, 3) reduced-frame waypoints, t (B,), scene_f batched -> v_f (B, N, 3)."""
        code, zr = self.encoder(scene_f, cond.obstacle_query)
        z = film_input(self, t, cond, code)
        xt = x_f.transpose(1, 2)                                            # (B, 3, N)
        w = xt[:, 1:3, None, :]                                             # (B, 2, 1, N)
        inv_in = [xt[:, :1], magnitude(w), waypoint_index(x_f).transpose(1, 2)]
        rot_in = [w]
        if self.local_geometry:
            lg = local_geometry_features(x_f, scene_f).transpose(1, 2)      # (B, 4, N): d, g_a, g_y, g_z
            inv_in.append(lg[:, :2])
            rot_in.append(lg[:, 2:4, None, :])
        inv = self.inp0(torch.cat(inv_in, 1))                               # (B, C0, N)
        rot = self.inp1(torch.cat(rot_in, 2))                               # (B, 2, C1, N)
        for block in self.blocks:
            inv, rot = block(inv, rot, z, zr)
        v_a = self.head0(inv)                                               # (B, 1, N)
        v_w = self.head1(self.head_norm(rot))[:, :, 0]                      # (B, 2, N)
        return torch.cat([v_a, v_w], 1).transpose(1, 2)                     # (B, N, 3)

"""The world-frame SO(3)-equivariant trunk: the symmetry by architecture, with no frame.

Used behind the ``World`` frame, whose query is (s, g). Translation is handled by the query: every
position is read relative to m = (s + g) / 2 and the query enters as u = g - s, so the network is
translation-invariant exactly; rotation by architecture: every map commutes with Q in SO(3)
(``so3_layers``), so the world field is SE(3)-equivariant,

    v(Q x + tau, t | Q s + tau, Q g + tau, Q O + tau) = Q v(x, t | s, g, O),

exactly at initialisation and throughout training, for spheres and turned boxes alike (a box's
axes turn as vectors). It is the world-frame counterpart of ``SO2EquivariantTCN``: the same layout
(dilated residual blocks, FiLM, time embedding, one pooled obstacle code) with SO(3) features:
``channels / 2`` scalar channels and ``vector_channels`` (default ``channels / 4``) vector ones.

Inputs per waypoint, p = x - m:
    scalars  tau, |p|, p . u_hat [, d, grad d . u_hat, grad d . p]
    vectors  p, u [, grad d]
FiLM: an invariant z = [time(t), query(|u|), code] and a vector code zv = [u, the encoder's
vector code], the latter as a per-channel vector shift. Each block:

    a' = GN(Conv_dil([sca, |vec|])),  b' = VectorNorm(VConv_dil(vec)),  FiLM(z, zv),
    a' = SiLU(a'),  b' = b' * sigmoid(Conv1x1(a')),
    sca += Conv1x1([a', |b'|]),  vec += VConv1x1(b')
Output: the world velocity v = head(vec) (B, N, 3). The encoder is ``SO3PointNetEncoder``
(e3nn's tensor product on the obstacles).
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
from .so3_layers import SO3FiLM, VectorConv1d, VectorNorm, vector_norm
from .so3_pointnet import SO3PointNetEncoder
from .tcn import dilation_schedule, waypoint_index

#: the world frame's query: (s, g)
WORLD_QUERY_DIM = 6


class SO3ResidualBlock(nn.Module):
    def __init__(self, c0: int, c1: int, z_dim: int, zv_dim: int, dilation: int, kernel_size: int,
                 groups: int):
        super().__init__()
        pad = dilation * (kernel_size - 1) // 2
        self.conv0 = nn.Conv1d(c0 + c1, c0, kernel_size, dilation=dilation, padding=pad)
        self.conv1 = VectorConv1d(c1, c1, kernel_size, dilation)
        self.norm0 = nn.GroupNorm(groups, c0)
        self.norm1 = VectorNorm(c1)
        self.film = SO3FiLM(z_dim, c0, c1, zv_dim)
        self.act = nn.SiLU()
        self.gate = PointwiseConv1d(c0, c1)
        self.out0 = PointwiseConv1d(c0 + c1, c0)
        self.out1 = VectorConv1d(c1, c1, 1)

    def forward(self, sca, vec, z, zv):
        a = self.norm0(self.conv0(torch.cat([sca, vector_norm(vec)], 1)))   # (B, C0, N)
        b = self.norm1(self.conv1(vec))                                      # (B, 3, C1, N)
        a, b = self.film(a, b, z, zv)
        a = self.act(a)
        b = b * torch.sigmoid(self.gate(a))[:, None]
        return sca + self.out0(torch.cat([a, vector_norm(b)], 1)), vec + self.out1(b)


class SO3EquivariantTCN(nn.Module):
    def __init__(self, channels: int = 64, n_blocks: int = 5,
                 dilations: Sequence[int] = (1, 2, 4, 8, 16, 32), cond_dim: int = WORLD_QUERY_DIM,
                 time_dim: int = 64, local_geometry: bool = False,
                 encoder: SO3PointNetEncoder | None = None, kernel_size: int = 3, groups: int = 8,
                 vector_channels: int | None = None, state_features: int = 3, velocity_dim: int = 3,
                 space: StateSpace | None = None):
        super().__init__()
        if space is not None and not isinstance(space, Euclidean3):
            raise ValueError(f"SO3EquivariantTCN is built for the point mass (Euclidean3), "
                             f"got space {space!r}")
        if (state_features, velocity_dim) != (3, 3):
            raise ValueError("SO3EquivariantTCN is built for the point mass (state_features 3, "
                             "velocity_dim 3), "
                             f"got {state_features}, {velocity_dim}")
        if cond_dim != WORLD_QUERY_DIM:
            raise ValueError(f"SO3EquivariantTCN reads the world frame's query (s, g): cond_dim must be "
                             f"{WORLD_QUERY_DIM} (frame lit_symplan.frames.World), got {cond_dim}")
        if channels % 2:
            raise ValueError(f"SO3EquivariantTCN uses channels/2 scalar channels: channels must be even, "
                             f"got {channels}")
        c0 = channels // 2
        c1 = channels // 4 if vector_channels is None else int(vector_channels)
        if c1 < 1:
            raise ValueError(f"SO3EquivariantTCN needs at least one vector channel, got {c1}")
        if c0 % groups:
            raise ValueError(f"scalar channels {c0} (= channels/2) must be divisible by groups={groups}")
        if kernel_size % 2 != 1:
            raise ValueError(f"kernel_size must be odd, got {kernel_size}")
        self.state_features, self.velocity_dim = 3, 3
        self.channels, self.n_blocks, self.cond_dim = channels, n_blocks, cond_dim
        self.c0, self.c1 = c0, c1
        self.local_geometry = bool(local_geometry)
        self.encoder = SO3PointNetEncoder() if encoder is None else encoder
        if not isinstance(self.encoder, SO3PointNetEncoder):
            raise ValueError(f"SO3EquivariantTCN needs an SO3PointNetEncoder, "
                             f"got {type(self.encoder).__name__}")
        self.time = TimeMLP(time_dim)
        self.query = nn.Sequential(nn.Linear(1, time_dim), nn.SiLU(), nn.Linear(time_dim, time_dim))
        z_dim = 2 * time_dim + self.encoder.out_dim
        zv_dim = 1 + self.encoder.vec_dim
        self.z_act = nn.SiLU()
        n_sca, n_vec = (6, 3) if self.local_geometry else (3, 2)
        self.inp0 = PointwiseConv1d(n_sca, c0)
        self.inp1 = VectorConv1d(n_vec, c1, 1)
        self.blocks = nn.ModuleList(SO3ResidualBlock(c0, c1, z_dim, zv_dim, d, kernel_size, groups)
                                    for d in dilation_schedule(n_blocks, dilations))
        self.head_norm = VectorNorm(c1)
        self.head = VectorConv1d(c1, 1, 1)

    def encode(self, scene_f: Scene, cond: Conditioning) -> torch.Tensor:
        """The invariant pooled obstacle code (B, out_dim)."""
        return self.encoder(scene_f, cond.query)[0]

    def forward(self, x_f: torch.Tensor, t: torch.Tensor, scene_f: Scene, cond: Conditioning) -> torch.Tensor:
        """x_f (B, N, 3) world waypoints, t (B,), scene_f the world scene batched, cond.query (s, g)
        -> v (B, N, 3) world velocities."""
        if cond.query.shape[-1] != WORLD_QUERY_DIM:
            raise ValueError(f"SO3EquivariantTCN reads the query (s, g) (B, 6), "
                             f"got {tuple(cond.query.shape)}")
        s, g = cond.query[:, :3], cond.query[:, 3:]
        m, u = 0.5 * (s + g), g - s
        u_len = vector_norm(u, -1)[:, None]                                 # (B, 1)
        u_hat = u / u_len
        code, zv_obs = self.encoder(scene_f, cond.query)
        z = self.z_act(torch.cat([self.time(t), self.query(u_len), code], -1))
        zv = torch.cat([u[:, :, None], zv_obs], -1)                          # (B, 3, 1 + vec_dim)
        p = x_f - m[:, None]                                                 # (B, N, 3)
        uN = u_hat[:, None].expand_as(p)
        sca_in = [waypoint_index(x_f), vector_norm(p, -1)[..., None], (p * uN).sum(-1, keepdim=True)]
        vec_in = [p, u[:, None].expand_as(p)]
        if self.local_geometry:
            lg = local_geometry_features(x_f, scene_f)                      # (B, N, 4): d, grad d (world)
            grad = lg[..., 1:4]
            sca_in += [lg[..., :1], (grad * uN).sum(-1, keepdim=True), (grad * p).sum(-1, keepdim=True)]
            vec_in.append(grad)
        sca = self.inp0(torch.cat(sca_in, -1).transpose(1, 2))              # (B, C0, N)
        vec = self.inp1(torch.stack(vec_in, -1).permute(0, 2, 3, 1))        # (B, 3, C1, N)
        for block in self.blocks:
            sca, vec = block(sca, vec, z, zv)
        v = self.head(self.head_norm(vec))[:, :, 0]                          # (B, 3, N)
        return v.transpose(1, 2)                                             # (B, N, 3)

"""The obstacle encoder for the SO(2) backbone: invariant code plus a rotating code.

Each obstacle in the reduced frame is split by frequency (a = axial, w = y + i z):
    invariant (17): c_a, |c_w|, r, h (3), the axial parts of the three box axes (3),
                    type one-hot (2), Re and Im of conj(c_w) * axis_w_k (6, relative phases)
    rotating (4):   c_w and the (y, z) parts of the three box axes (spheres: c_w, 0, 0, 0)
A per-obstacle equivariant MLP (complex-linear on rot, gates from inv, magnitudes into inv)
is followed by pools that keep the symmetry: a masked max over obstacles for the invariant
code (B, out_dim) (max-pooling rotating features would break equivariance), and for the
rotating code (B, 2, out_dim // 4) a softmax-weighted sum whose weights are invariant scores.
As in ``PointNetEncoder`` padded obstacles are masked out and box axes are taken as given.
"""
from __future__ import annotations

import torch
from torch import nn

from ..geometry.scene import Scene
from ..scene_memo import scene_memoized
from .pointnet import masked_max
from .so2_layers import ComplexLinear

INV_FEATURES, ROT_FEATURES = 17, 4


def so2_obstacle_features(scene: Scene):
    """Frame scene batched over B -> inv (B, O, 17), rot (B, O, 2, 4), mask (B, O)."""
    if not scene.is_batched:
        raise ValueError("so2_obstacle_features takes a scene batched over B")
    c_s, r_s = scene.sphere_centers, scene.sphere_radii
    c_b, h_b, R_b = scene.box_centers, scene.box_half_extents, scene.box_rotations
    B, S, K = r_s.shape[0], r_s.shape[-1], h_b.shape[-2]

    def split(c):
        return c[..., 0], torch.stack([c[..., 1], c[..., 2]], -1)           # a, (re, im)

    a_s, w_s = split(c_s)
    a_b, w_b = split(c_b)
    ax_a = R_b[..., 0, :]                                                   # (B, K, 3) axial parts
    ax_w = torch.stack([R_b[..., 1, :], R_b[..., 2, :]], -2)                # (B, K, 2, 3)
    # conj(c_w) * axis_w: Re = c_re ax_re + c_im ax_im, Im = c_re ax_im - c_im ax_re
    rel_re = w_b[..., 0:1] * ax_w[..., 0, :] + w_b[..., 1:2] * ax_w[..., 1, :]
    rel_im = w_b[..., 0:1] * ax_w[..., 1, :] - w_b[..., 1:2] * ax_w[..., 0, :]
    z = c_s.new_zeros
    one_s = z(B, S, 2)
    one_s[..., 0] = 1
    one_b = z(B, K, 2)
    one_b[..., 1] = 1
    inv_s = torch.cat([a_s[..., None], w_s.norm(dim=-1, keepdim=True), r_s[..., None], z(B, S, 6), one_s,
                       z(B, S, 6)], -1)
    inv_b = torch.cat([a_b[..., None], w_b.norm(dim=-1, keepdim=True), z(B, K, 1), h_b, ax_a, one_b,
                       rel_re, rel_im], -1)
    rot_s = torch.cat([w_s[..., None], z(B, S, 2, 3)], -1)                 # (B, S, 2, 4)
    rot_b = torch.cat([w_b[..., None], ax_w], -1)                           # (B, K, 2, 4)
    m_s, m_b = scene.sphere_mask, scene.box_mask
    m_s = torch.ones(B, S, dtype=torch.bool, device=c_s.device) if m_s is None else m_s.to(c_s.device)
    m_b = torch.ones(B, K, dtype=torch.bool, device=c_b.device) if m_b is None else m_b.to(c_b.device)
    return torch.cat([inv_s, inv_b], 1), torch.cat([rot_s, rot_b], 1), torch.cat([m_s, m_b], 1)


class SO2MLPLayer(nn.Module):
    """(inv, rot) -> (inv', rot'):  inv' = SiLU(L(inv) + M(|rot|)),  rot' = C(rot) * sigmoid(G(inv'))."""

    def __init__(self, inv_in: int, rot_in: int, inv_out: int, rot_out: int, last: bool = False):
        super().__init__()
        self.lin = nn.Linear(inv_in + rot_in, inv_out)
        self.clin = ComplexLinear(rot_in, rot_out)
        self.gate = nn.Linear(inv_out, rot_out)
        self.act = nn.Identity() if last else nn.SiLU()

    def forward(self, inv, rot):
        inv = self.act(self.lin(torch.cat([inv, _mag(rot)], -1)))
        rot = self.clin(rot) * torch.sigmoid(self.gate(inv))[..., None, :]
        return inv, rot


def _mag(rot: torch.Tensor) -> torch.Tensor:
    """(..., 2, C) -> (..., C) smoothed magnitude."""
    return torch.sqrt(rot.select(-2, 0) ** 2 + rot.select(-2, 1) ** 2 + 1e-6)


class SO2PointNetEncoder(nn.Module):
    query_dim = 0

    def __init__(self, hidden: int = 256, out_dim: int = 128, n_layers: int = 3):
        super().__init__()
        if n_layers < 1:
            raise ValueError(f"SO2PointNetEncoder needs n_layers >= 1, got {n_layers}")
        self.hidden, self.out_dim = hidden, out_dim
        self.rot_dim = max(out_dim // 4, 1)
        inv_dims = [INV_FEATURES] + [hidden] * (n_layers - 1) + [out_dim]
        rot_dims = [ROT_FEATURES] + [max(hidden // 4, 1)] * (n_layers - 1) + [self.rot_dim]
        self.layers = nn.ModuleList(SO2MLPLayer(inv_dims[i], rot_dims[i], inv_dims[i + 1], rot_dims[i + 1],
                                                last=i == n_layers - 1) for i in range(n_layers))
        self.score = nn.Linear(out_dim, self.rot_dim)

    @property
    def query_overhead(self) -> int:
        return 0

    @scene_memoized
    def forward(self, scene_f: Scene, obstacle_query=None):
        """-> (code (B, out_dim) invariant, rot_code (B, 2, rot_dim) rotating)."""
        if obstacle_query is not None:
            raise ValueError("the SO(2) encoder takes no obstacle query (it is for the reduced frame)")
        inv, rot, mask = so2_obstacle_features(scene_f)
        for layer in self.layers:
            inv, rot = layer(inv, rot)
        code = masked_max(inv, mask)                                        # (B, out_dim)
        score = self.score(inv).masked_fill(~mask[..., None], float("-inf"))   # (B, O, rot_dim)
        alpha = torch.nan_to_num(torch.softmax(score, dim=1))               # rows with no obstacle: 0
        rot_code = (alpha[:, :, None, :] * rot).sum(1)                      # (B, 2, rot_dim)
        return code, rot_code

"""The obstacle encoder of the world-frame SO(3) backbone: an invariant code and a vector code.

Each obstacle is described relative to the query, by what turns with the whole problem:
    scalars (6): r (spheres), h (3, boxes), type one-hot (2)
    vectors (5): c - m, the three box axes (columns of R_box; zero for spheres), u = g - s
with m = (s + g) / 2. The first layer is an e3nn tensor product of these features with
themselves, ``6x0e + 5x1o (x) 6x0e + 5x1o -> hidden x 0e + hidden/4 x 1o``: its scalar outputs are
learned mixtures of products of scalars and of every dot product of two vectors (where the
obstacle lies along the query, how each box axis meets it), its vector outputs scalars times
vectors. Parity is kept (no cross products), so the encoder commutes with every orthogonal map.
Then gated equivariant layers (real linear on vectors, gates from scalars, norms into scalars)
and pools that keep the symmetry: a masked max over obstacles for the invariant code (B, out_dim)
and, for the vector code (B, 3, out_dim // 4), a softmax-weighted sum with invariant weights.
Padded obstacles are masked out; box axes are taken as given (their sign is the scene's).
"""
from __future__ import annotations

import torch
from torch import nn

from ..geometry.scene import Scene
from ..scene_memo import scene_memoized
from .pointnet import masked_max
from .so3_layers import VectorLinear, vector_norm

SCALAR_FEATURES, VECTOR_FEATURES = 6, 5


def so3_obstacle_features(scene: Scene, start: torch.Tensor, goal: torch.Tensor):
    """World scene batched over B, start / goal (B, 3) -> sca (B, O, 6), vec (B, O, 3, 5), mask (B, O)."""
    if not scene.is_batched:
        raise ValueError("so3_obstacle_features takes a scene batched over B")
    c_s, r_s = scene.sphere_centers, scene.sphere_radii
    c_b, h_b, R_b = scene.box_centers, scene.box_half_extents, scene.box_rotations
    B, S, K = r_s.shape[0], r_s.shape[-1], h_b.shape[-2]
    m, u = 0.5 * (start + goal), goal - start
    z = c_s.new_zeros
    one_s, one_b = z(B, S, 2), z(B, K, 2)
    one_s[..., 0] = 1
    one_b[..., 1] = 1
    sca = torch.cat([torch.cat([r_s[..., None], z(B, S, 3), one_s], -1),
                     torch.cat([z(B, K, 1), h_b, one_b], -1)], 1)                    # (B, O, 6)
    vec_s = torch.cat([(c_s - m[:, None])[..., None], z(B, S, 3, 3)], -1)           # (B, S, 3, 4)
    vec_b = torch.cat([(c_b - m[:, None])[..., None], R_b], -1)                     # (B, K, 3, 4)
    vec = torch.cat([vec_s, vec_b], 1)
    vec = torch.cat([vec, u[:, None, :, None].expand(B, S + K, 3, 1)], -1)          # (B, O, 3, 5)
    m_s, m_b = scene.sphere_mask, scene.box_mask
    m_s = torch.ones(B, S, dtype=torch.bool, device=c_s.device) if m_s is None else m_s.to(c_s.device)
    m_b = torch.ones(B, K, dtype=torch.bool, device=c_b.device) if m_b is None else m_b.to(c_b.device)
    return sca, vec, torch.cat([m_s, m_b], 1)


def _irreps_flat(sca: torch.Tensor, vec: torch.Tensor) -> torch.Tensor:
    """(..., C0), (..., 3, C1) -> (..., C0 + 3 C1) in e3nn's layout (each vector's 3 numbers together)."""
    return torch.cat([sca, vec.transpose(-1, -2).flatten(-2)], -1)


class SO3GatedLayer(nn.Module):
    """(sca, vec) -> (sca', vec'):  sca' = SiLU(L([sca, |vec|])),  vec' = V(vec) * sigmoid(G(sca'))."""

    def __init__(self, sca_in: int, vec_in: int, sca_out: int, vec_out: int, last: bool = False):
        super().__init__()
        self.lin = nn.Linear(sca_in + vec_in, sca_out)
        self.vlin = VectorLinear(vec_in, vec_out)
        self.gate = nn.Linear(sca_out, vec_out)
        self.act = nn.Identity() if last else nn.SiLU()

    def forward(self, sca, vec):
        sca = self.act(self.lin(torch.cat([sca, vector_norm(vec, -2)], -1)))
        return sca, self.vlin(vec) * torch.sigmoid(self.gate(sca))[..., None, :]


class SO3PointNetEncoder(nn.Module):
    #: numbers the frame appends to each obstacle: none (the query comes in as vectors instead)
    query_dim = 0

    def __init__(self, hidden: int = 128, out_dim: int = 128, n_layers: int = 3):
        super().__init__()
        if n_layers < 2:
            raise ValueError(f"SO3PointNetEncoder needs n_layers >= 2 (the tensor product, then "
                             f"at least one gated layer), got {n_layers}")
        from e3nn import o3  # here, so that importing the models package stays light
        self.hidden, self.out_dim = hidden, out_dim
        self.vec_hidden, self.vec_dim = max(hidden // 4, 1), max(out_dim // 4, 1)
        irreps_in = f"{SCALAR_FEATURES}x0e + {VECTOR_FEATURES}x1o"
        self.tp = o3.FullyConnectedTensorProduct(irreps_in, irreps_in, f"{hidden}x0e + {self.vec_hidden}x1o")
        self.bias = nn.Parameter(torch.zeros(hidden))
        self.tp_gate = nn.Linear(hidden, self.vec_hidden)
        sca_dims = [hidden] * (n_layers - 1) + [out_dim]
        vec_dims = [self.vec_hidden] * (n_layers - 1) + [self.vec_dim]
        self.layers = nn.ModuleList(SO3GatedLayer(sca_dims[i], vec_dims[i], sca_dims[i + 1], vec_dims[i + 1],
                                                  last=i == n_layers - 2) for i in range(n_layers - 1))
        self.score = nn.Linear(out_dim, self.vec_dim)

    @property
    def query_overhead(self) -> int:
        return 0

    @scene_memoized
    def forward(self, scene: Scene, query: torch.Tensor):
        """World scene batched over B, query (B, 6) = (s, g) -> (code (B, out_dim) invariant,
        vector code (B, 3, out_dim // 4) turning with the problem)."""
        if query is None or query.shape[-1] != 6:
            got = None if query is None else tuple(query.shape)
            raise ValueError(f"SO3PointNetEncoder reads the world frame's query (s, g) (B, 6), got {got}")
        sca, vec, mask = so3_obstacle_features(scene, query[:, :3], query[:, 3:])
        x = _irreps_flat(sca, vec)
        y = self.tp(x, x)
        H = self.hidden
        sca = torch.nn.functional.silu(y[..., :H] + self.bias)
        vec = y[..., H:].unflatten(-1, (self.vec_hidden, 3)).transpose(-1, -2)          # (B, O, 3, Hv)
        vec = vec * torch.sigmoid(self.tp_gate(sca))[..., None, :]
        for layer in self.layers:
            sca, vec = layer(sca, vec)
        code = masked_max(sca, mask)                                                    # (B, out_dim)
        score = self.score(sca).masked_fill(~mask[..., None], float("-inf"))           # (B, O, vec_dim)
        alpha = torch.nan_to_num(torch.softmax(score, dim=1))                           # no obstacle: 0
        return code, (alpha[:, :, None, :] * vec).sum(1)                                # (B, 3, vec_dim)

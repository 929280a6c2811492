"""The plain trunk: a dilated temporal convolutional network over the 64 waypoints.

WaveNet-style (van den Oord et al. 2016) residual blocks, each

    h = Conv1d_dilated(x) -> GroupNorm -> FiLM(z) -> SiLU -> Conv1x1,    x <- x + h

with z = [time embedding, query embedding, obstacle code] (B, z_dim) the same for every
waypoint (paper Sec. 4.1). Inputs per waypoint: the frame features (``state_features``: the
coordinates, 3, or a pose's position and two rotation columns, 9), the waypoint index
tau = i/63 (1) and, with ``local_geometry``, [d, grad d] at each of the ``space``'s geometry
points (``local_geometry.py``: 4 for the point mass, 20 for the body's five spheres). Output:
(B, 64, velocity_dim) in the frame the input came in (3, or a pose's (v, omega), 6). Nothing
here is equivariant beyond the 1D conv's own structure.

As computed (the same function and parameters, fewer and faster passes; BENCHMARKS.md "The trunk
in rows"): the features flow as rows (B, N, C) (``rows.py``: each 1x1 convolution one matrix
product, the dilated ones oneDNN's channels-last kernel); each block's GroupNorm affine is folded
into its FiLM (``film.fold_norm_film``, for all blocks at once); and FiLM's projections of all
blocks are one product, split as W z = W_time SiLU(time(t)) + W_rest SiLU([query, code]) (z's SiLU
is elementwise), the second part (``film_context``) depending on the query and scene alone, so
that ``Planner`` computes it once per sampling call like the obstacle code (``scene_memo.py``), and
the first embedded once per step when every row shares its time (``objectives.one_time``).

Call: ``net(x_f, t, scene_f, cond) -> v_f`` with cond a ``frames.Conditioning``.

``set_compile(mode)`` runs the network's forward after the obstacle encoder (local-geometry
features, residual blocks, head) through ``torch.compile``: inductor fuses each block's
GroupNorm + FiLM + SiLU + residual around the convolutions, and the elementwise work of the
local features. The encoder stays eager, where ``Planner``'s once-per-call memo of its code
lives. The parameters, their names and the state_dict are untouched, so a checkpoint
of a compiled run loads into an eager network and back; ``set_compile(None)`` turns it off.
Shapes are static (``dynamic=False``): each new batch size (and grad / no-grad, autocast on /
off) compiles once more. BENCHMARKS.md "torch.compile" has the measured gains.

``line_offset=True`` (a probe, not the paper's trunk) adds to each waypoint's input its offset from
the straight line between the path's two pinned endpoints, x_i - ((1 - tau_i) x_0 + tau_i x_63)
(positions, 3): the query entering per waypoint, not only through FiLM. It is computed from the
frame waypoints themselves, so it is a function of the frame input and keeps every frame's
equivariance.

``obstacle_attention=k`` (a probe, not the paper's trunk; 0 = off) adds after each of the last
k blocks a cross-attention from each waypoint to the obstacle tokens (``obstacle_attention.py``).
"""
from __future__ import annotations

from typing import Sequence

import torch
import torch.nn.functional as F
from torch import nn

from ..frames.base import Conditioning
from ..geometry.scene import Scene
from ..geometry.spaces import Euclidean3, StateSpace
from ..scene_memo import scene_memoized
from .embeddings import TimeMLP
from .film import FiLM, fold_norm_film
from .fused_tcn import FUSED_ROWS, fused_context, fused_forward, fused_frame_context, fused_reason
from .local_geometry import local_geometry_dim, local_geometry_features
from .obstacle_attention import ObstacleCrossAttention
from .pointnet import PointNetEncoder, masked_max
from .rows import conv_rows, group_norm_rows, linear_rows, rows


def waypoint_index(x: torch.Tensor) -> torch.Tensor:
    """tau_i = i / (N - 1): (B, N, ...) -> (B, N, 1); invariant under every rigid motion."""
    N = x.shape[1]
    return torch.linspace(0, 1, N, dtype=x.dtype, device=x.device).expand(x.shape[0], N)[..., None]


def line_offsets(x_f: torch.Tensor) -> torch.Tensor:
    """(B, N, >= 3) -> (B, N, 3): each waypoint's position minus the straight line between the
    first and last waypoint (the pinned start and goal) at its index."""
    p, tau = x_f[..., :3], waypoint_index(x_f)
    return p - ((1 - tau) * p[:, :1] + tau * p[:, -1:])


def film_input(net, t: torch.Tensor, cond: Conditioning, code: torch.Tensor) -> torch.Tensor:
    """z = SiLU([time(t), query(cond.query) if the net reads one, code]): what FiLM sees (B, z_dim)."""
    return net.z_act(torch.cat([net.time(t), *query_and_code(net, cond, code)], -1))


def query_and_code(net, cond: Conditioning, code: torch.Tensor) -> list[torch.Tensor]:
    """z's parts after the time embedding: [query embedding (if the net reads one), code]."""
    if net.query is None:
        return [code]
    if cond.query.shape[-1] != net.cond_dim:
        raise ValueError(f"network has cond_dim={net.cond_dim} but the frame supplies "
                         f"{cond.query.shape[-1]} query numbers")
    return [net.query(cond.query), code]


def block_modulation(net, t: torch.Tensor, cond: Conditioning, code: torch.Tensor) -> torch.Tensor:
    """Every block's per-channel (scale, shift) of its normalised features, (B, n_blocks, 2, C): FiLM's
    projection of z for all blocks at once, with each GroupNorm's affine folded in (``fold_norm_film``)."""
    context, w_time, norm_weight, norm_bias = net.film_context(cond.query, code)
    if t.dim() == 1 and t.shape[0] > 1 and t.stride(0) == 0:    # one time for every row (objectives.one_time)
        gb = context + net.z_act(net.time(t[:1])) @ w_time.t()
    else:
        gb = torch.addmm(context, net.z_act(net.time(t)), w_time.t())
    gamma, beta = gb.view(gb.shape[0], len(net.blocks), 2, net.channels).unbind(2)
    return torch.stack(fold_norm_film(gamma, beta, norm_weight, norm_bias), 2)


def trunk(net, h: torch.Tensor, modulation: torch.Tensor, tokens=None, mask=None) -> torch.Tensor:
    """The blocks (and attention probe) and the head: rows (B, N, C), the blocks' modulation
    (B, n_blocks, 2, C) -> (B, N, velocity_dim)."""
    for i, block in enumerate(net.blocks):
        h = block(h, modulation[:, i])
        if tokens is not None and str(i) in net.attention:
            h = net.attention[str(i)](h, tokens, mask)
    norm, act, out = net.head
    return linear_rows(out, act(group_norm_rows(norm, h)))


COMPILE_MODES = ("default", "reduce-overhead", "max-autotune", "max-autotune-no-cudagraphs")
_COMPILED: dict = {}


def waypoint_features(net, x_f: torch.Tensor, scene_f: Scene) -> torch.Tensor:
    """What the trunk reads at each waypoint: (B, N, in_dim), see the module docstring."""
    feats = [x_f, waypoint_index(x_f)]
    if net.line_offset:
        feats.append(line_offsets(x_f))
    if net.local_geometry:
        feats.append(local_geometry_features(x_f, scene_f, net.space))
    return torch.cat(feats, -1)


def trunk_inputs(net, x_f, t, scene_f, cond, code) -> tuple[torch.Tensor, torch.Tensor]:
    """The trunk's input rows (B, N, C) and the blocks' modulation (B, n_blocks, 2, C), given the code."""
    return linear_rows(net.inp, waypoint_features(net, x_f, scene_f)), block_modulation(net, t, cond, code)


def network_forward(net, x_f, t, scene_f, cond, code, tokens=None, mask=None) -> torch.Tensor:
    """``DilatedTCN.forward`` after the obstacle encoder (what ``compiled_forward`` compiles; the
    encoder stays eager, where ``Planner``'s once-per-call memo of its output lives)."""
    h, modulation = trunk_inputs(net, x_f, t, scene_f, cond, code)
    return trunk(net, h, modulation, tokens, mask)                            # (B, N, velocity_dim)


def textbook_forward(net, x_f, t, scene_f, cond, code, tokens=None, mask=None) -> torch.Tensor:
    """``network_forward`` as the paper writes the trunk: (B, C, N) features, every convolution an
    ``nn.Conv1d`` (oneDNN's NCW kernels), GroupNorm with its affine, then FiLM of z, block by block.
    The same function of the same parameters; the reference the fast forms are tested and timed
    against (tests/models/test_trunk_rows.py, benchmarks/trunk_layout.py)."""
    h = net.inp(waypoint_features(net, x_f, scene_f).transpose(1, 2))
    z = film_input(net, t, cond, code)
    for i, b in enumerate(net.blocks):
        h = h + b.out(b.act(b.film(b.norm(b.conv(h)), z)))
        if tokens is not None and str(i) in net.attention:
            h = net.attention[str(i)](h.transpose(1, 2), tokens, mask).transpose(1, 2)
    return net.head(h).transpose(1, 2)


def compiled_forward(mode: str):
    """``network_forward`` through ``torch.compile(mode=mode, dynamic=False)``, one per mode.

    A plain function of the network, not a bound method: a deep copy of the network (the EMA's
    ``AveragedModel``) then runs its own weights through it, never the original's."""
    if mode not in COMPILE_MODES:
        raise ValueError(f"compile mode must be one of {COMPILE_MODES}, got {mode!r}")
    if mode not in _COMPILED:
        _COMPILED[mode] = torch.compile(network_forward, mode=None if mode == "default" else mode,
                                        dynamic=False)
    return _COMPILED[mode]


def compile_networks(module: nn.Module, mode: str | None = "default") -> int:
    """``set_compile(mode)`` on every network inside ``module`` that has one (the DilatedTCN
    trunks); returns how many. ValueError when there is none (e.g. the SO(2) trunk), so asking
    for compilation never silently does nothing."""
    nets = [m for m in module.modules() if isinstance(m, DilatedTCN)]
    if mode is not None and not nets:
        raise ValueError(f"compile: {type(module).__name__} holds no DilatedTCN trunk to compile "
                         "(torch.compile is wired for DilatedTCN only)")
    for net in nets:
        net.set_compile(mode)
    return len(nets)


def dilation_schedule(n_blocks: int, dilations: Sequence[int]) -> list[int]:
    """Cycle ``dilations`` over ``n_blocks`` blocks."""
    if not dilations or any(int(d) < 1 for d in dilations):
        raise ValueError(f"dilations must be positive integers, got {list(dilations)}")
    return [int(dilations[i % len(dilations)]) for i in range(n_blocks)]


class ResidualBlock(nn.Module):
    def __init__(self, channels: int, z_dim: int, dilation: int, kernel_size: int = 3, groups: int = 8):
        super().__init__()
        self.conv = nn.Conv1d(channels, channels, kernel_size, dilation=dilation,
                              padding=dilation * (kernel_size - 1) // 2)
        self.norm = nn.GroupNorm(groups, channels)
        self.film = FiLM(z_dim, channels)
        self.act = nn.SiLU()
        self.out = nn.Conv1d(channels, channels, 1)

    def forward(self, x: torch.Tensor, modulation: torch.Tensor) -> torch.Tensor:
        """Rows x (B, N, C), this block's (scale, shift) (B, 2, C) (``block_modulation``) -> rows."""
        h = F.group_norm(conv_rows(self.conv, x), self.norm.num_groups, None, None, self.norm.eps)
        scale, shift = modulation[..., None, None].unbind(1)                        # (B, C, 1, 1) each
        return x + linear_rows(self.out, rows(self.act(torch.addcmul(shift, h, scale))))


class DilatedTCN(nn.Module):
    """The paper's trunk. See ``lit_symplan.models.sizes`` for the paper and CPU sizes."""

    def __init__(self, channels: int = 192, n_blocks: int = 8,
                 dilations: Sequence[int] = (1, 2, 4, 8, 16, 32), cond_dim: int = 1,
                 time_dim: int = 128, local_geometry: bool = False,
                 encoder: PointNetEncoder | None = None, kernel_size: int = 3, groups: int = 8,
                 obstacle_attention: int = 0, attention_heads: int = 4, state_features: int = 3,
                 velocity_dim: int = 3, line_offset: bool = False, space: StateSpace | None = None):
        super().__init__()
        if space is None and state_features == 3:
            space = Euclidean3()
        if space is not None and not isinstance(space, StateSpace):
            raise ValueError(f"space must be a lit_symplan StateSpace, got {type(space).__name__}")
        if space is not None and space.feature_dim != state_features:
            raise ValueError(f"state_features={state_features} but {space!r} gives {space.feature_dim} "
                             f"frame features per waypoint")
        if local_geometry and space is None:
            raise ValueError(f"local_geometry with state_features={state_features} needs the state space "
                             "that says where the robot reads the geometry (space: ...)")
        self.space = space           # where local geometry is read (linked from the frame's space)
        if kernel_size % 2 != 1:
            raise ValueError(f"kernel_size must be odd (same-length output), got {kernel_size}")
        if channels % groups:
            raise ValueError(f"channels={channels} must be divisible by groups={groups}")
        if cond_dim < 0:
            raise ValueError(f"cond_dim must be >= 0, got {cond_dim}")
        self.channels, self.n_blocks, self.cond_dim = channels, n_blocks, cond_dim
        self.state_features, self.velocity_dim = int(state_features), int(velocity_dim)
        self.local_geometry, self.line_offset = bool(local_geometry), bool(line_offset)
        self.encoder = PointNetEncoder() if encoder is None else encoder
        self.time = TimeMLP(time_dim)
        self.query = nn.Sequential(nn.Linear(cond_dim, time_dim), nn.SiLU(), nn.Linear(time_dim, time_dim)) \
            if cond_dim else None
        z_dim = time_dim * (2 if cond_dim else 1) + self.encoder.out_dim
        self.z_act = nn.SiLU()
        in_dim = (self.state_features + 1 + (local_geometry_dim(space) if self.local_geometry else 0)
                  + (3 if self.line_offset else 0))
        self.inp = nn.Conv1d(in_dim, channels, 1)
        self.blocks = nn.ModuleList(ResidualBlock(channels, z_dim, d, kernel_size, groups)
                                    for d in dilation_schedule(n_blocks, dilations))
        self.head = nn.Sequential(nn.GroupNorm(groups, channels), nn.SiLU(),
                                  nn.Conv1d(channels, self.velocity_dim, 1))
        if int(obstacle_attention) != obstacle_attention or not 0 <= obstacle_attention <= n_blocks:
            raise ValueError(f"obstacle_attention must be a number of blocks in 0..{n_blocks}, "
                             f"got {obstacle_attention}")
        self.obstacle_attention = int(obstacle_attention)
        # attention after the last k blocks, where the features already hold the path's shape
        self.attention = nn.ModuleDict({
            str(i): ObstacleCrossAttention(channels, self.encoder.out_dim, attention_heads, groups)
            for i in range(n_blocks - self.obstacle_attention,
                           n_blocks)}) if self.obstacle_attention else None
        self.compile_mode: str | None = None
        # at most this many rows (B x 64) run as the fused numba forward (``fused_tcn``; 0: never)
        self.fused_rows = FUSED_ROWS

    def set_compile(self, mode: str | None = "default") -> "DilatedTCN":
        """Run forward through ``torch.compile`` (``mode`` one of ``COMPILE_MODES``; None: eager)."""
        if mode is not None:
            compiled_forward(mode)                  # validates the mode now, compiles on first call
        self.compile_mode = mode
        return self

    @scene_memoized
    def film_context(self, query: torch.Tensor, code: torch.Tensor) -> tuple[torch.Tensor, ...]:
        """What ``block_modulation`` needs besides t: the query-and-scene part of every block's FiLM
        projection with its bias (B, n_blocks * 2C), the time part's stacked weights
        (n_blocks * 2C, time_dim), and the blocks' GroupNorm weights and biases (n_blocks, C) each
        (None without an affine). Memoised per sampling call."""
        weights = torch.cat([b.film.proj.weight for b in self.blocks])
        bias = torch.cat([b.film.proj.bias for b in self.blocks])
        td = self.time.embed.dim
        rest = self.z_act(torch.cat(query_and_code(self, Conditioning(query), code), -1))
        norms = [b.norm for b in self.blocks]
        affine = norms[0].affine
        return (torch.addmm(bias, rest, weights[:, td:].t()), weights[:, :td],
                torch.stack([n.weight for n in norms]) if affine else None,
                torch.stack([n.bias for n in norms]) if affine else None)

    @scene_memoized
    def fused_context(self, scene_f: Scene, query: torch.Tensor):
        """``fused_tcn.fused_context``: the fused path's scene arrays and FiLM context, once per
        sampling call."""
        return fused_context(self, scene_f, query)

    @scene_memoized
    def fused_frame_context(self, scene: Scene, start: torch.Tensor, goal: torch.Tensor):
        """``fused_tcn.fused_frame_context``: the ``Reduced`` frame and the fused path's context from
        the world scene and the query, once per sampling call."""
        return fused_frame_context(self, scene, start, goal)

    def encode(self, scene_f: Scene, cond: Conditioning) -> torch.Tensor:
        """The pooled obstacle code (B, out_dim) as the trunk sees it."""
        return self.encoder(scene_f, cond.obstacle_query)

    def conditioning(self, t: torch.Tensor, scene_f: Scene, cond: Conditioning,
                     code: torch.Tensor | None = None) -> torch.Tensor:
        return film_input(self, t, cond, self.encode(scene_f, cond) if code is None else code)

    def forward(self, x_f: torch.Tensor, t: torch.Tensor, scene_f: Scene, cond: Conditioning) -> torch.Tensor:
        """x_f (B, N, state_features), t (B,), scene_f batched over B -> v_f (B, N, velocity_dim).
        A few rows without gradients on the CPU run as the fused kernels (``fused_tcn``)."""
        if not fused_reason(self, x_f, t, cond):
            return fused_forward(self, x_f, t, scene_f, cond)
        tokens = mask = None
        if self.attention is not None:                  # one encoder pass for the code and the tokens
            tokens, mask = self.encoder.tokens(scene_f, cond.obstacle_query)
            code = masked_max(tokens, mask)
        else:
            code = self.encode(scene_f, cond)
        run = network_forward if self.compile_mode is None else compiled_forward(self.compile_mode)
        return run(self, x_f, t, scene_f, cond, code, tokens, mask)

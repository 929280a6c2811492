"""The plain trunk at a few rows as one numba call: ``DilatedTCN.forward`` fused.

At batch 1 the network is 64 waypoints x 64 channels, about 14 MFLOP, but the torch forward is
some 150 operator calls, each costing more in dispatch and Python than in arithmetic
(BENCHMARKS.md "One query at a time"). Here the same function of the same parameters (the
obstacle encoder and its masked max, the query embedding, FiLM's projection with each GroupNorm's
affine folded in, the local geometry's [d, grad d], the input projection, the dilated blocks and
the head) runs as two serial numba calls: the query-and-scene part (``fused_context``, the code
and FiLM's context, once per sampling call like the torch path's memo) and the steps' part.

- On the ``Reduced`` frame of the point mass the frame runs as kernels too (``fused_field``,
  called by ``VelocityField.forward``): R, m, l and the scene in the frame once per sampling call
  (``fused_frame_context``, the query checked as ``query_frame`` checks it), then one call a step
  that maps the waypoints in, runs the trunk and turns the velocities back; another frame maps
  in torch and calls ``fused_forward``.
- Products of 32 or more inputs are BLAS's sgemm (``np.dot``), about twice the hand loop's rate
  at these sizes; SiLU is evaluated in float32 (expf).
- The weights are copied out once per network as float32 arrays (``FusedWeights``) and copied
  again when any parameter has changed since (their version counters and storage are compared at
  every call, which an optimiser step or ``load_state_dict`` bumps).
- The time embedding's part of FiLM is the torch code's own, once per distinct flow time (a
  sampler's step schedule repeats the same few times), per copy of the weights.
- Every sum runs in float32 as torch's does, in another order, and each GroupNorm's statistics in
  float64 (the frame's norms too): the outputs equal the torch forward's to about 1e-6
  (tests/models/test_fused_tcn.py holds every shipped checkpoint to 1e-5, the field's frame
  included).

``fused_reason(net, x_f, t, cond)`` says why the fused path does not apply ('' when it does); then
``DilatedTCN.forward`` runs the torch code, the reference: gradients enabled (training), a device
other than the CPU, a dtype other than float32, autocast, ``torch.compile``, the attention or
line-offset probes, a query-conditioned encoder, a state space other than the point mass's, or
more than ``net.fused_rows`` rows (B x 64; 0 turns the fused path off). Above a few hundred rows
torch's kernels win (BENCHMARKS.md), so the default stops at 256 (4 samples of one query).
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np
import torch

from ..geometry.compiled import _sdf_grad_row
from ..geometry.scene import Scene
from ..geometry.spaces import Euclidean3
from .registrations import registrations

#: the most rows (samples x waypoints) the fused path takes by default
FUSED_ROWS = 256
# "contract": a product and a sum may fuse into one FMA (as BLAS does); no other reordering
_JIT = dict(cache=True, fastmath={"contract"}, error_model="numpy")


def fused_reason(net, x_f: torch.Tensor, t: torch.Tensor, cond) -> str:
    """Why ``fused_forward`` does not apply to this call ('' when it does)."""
    from .pointnet import PointNetEncoder
    if not net.fused_rows:
        return "off (fused_rows 0)"
    if torch.is_grad_enabled():
        return "gradients enabled"
    if x_f.device.type != "cpu" or x_f.dtype != torch.float32 or t.dtype != torch.float32:
        return f"inputs {x_f.dtype} on {x_f.device.type}, not float32 on the CPU"
    if torch.is_autocast_enabled("cpu"):
        return "autocast"
    if net.compile_mode is not None:
        return f"torch.compile mode {net.compile_mode!r}"
    if net.attention is not None or net.line_offset:
        return "an attention or line-offset probe"
    if type(net.encoder) is not PointNetEncoder or net.encoder.query_dim or cond.obstacle_query is not None:
        return "not a plain PointNetEncoder"
    if type(net.space) is not Euclidean3 or net.state_features != 3 or net.velocity_dim != 3:
        return f"state space {net.space!r}, not the point mass"
    if x_f.dim() != 3 or x_f.shape[0] * x_f.shape[1] > net.fused_rows:
        return f"{x_f.shape[0] * x_f.shape[1] if x_f.dim() == 3 else '?'} rows > fused_rows {net.fused_rows}"
    return ""


def _f32(t: torch.Tensor) -> np.ndarray:
    return np.ascontiguousarray(t.detach().numpy(), dtype=np.float32)


class FusedWeights:
    """A network's parameters as the kernels read them: float32, matrices transposed to (in, out)."""

    def __init__(self, net):
        self.registrations, self.params = registrations(), list(net.parameters())
        self.key = weights_key(self.params)
        enc = [m for m in net.encoder.mlp if isinstance(m, torch.nn.Linear)]
        self.enc_w = tuple(_f32(m.weight.t()) for m in enc)
        self.enc_b = tuple(_f32(m.bias) for m in enc)
        q = [] if net.query is None else [m for m in net.query if isinstance(m, torch.nn.Linear)]
        self.query_w = tuple(_f32(m.weight.t()) for m in q) or (np.zeros((0, 0), np.float32),)
        self.query_b = tuple(_f32(m.bias) for m in q) or (np.zeros(0, np.float32),)
        self.has_query = net.query is not None
        td = net.time.embed.dim
        film_w = torch.cat([b.film.proj.weight for b in net.blocks])           # (n_blocks * 2C, z_dim)
        self.film_rest = _f32(film_w[:, td:].t())                               # (z_rest, n_blocks * 2C)
        self.film_bias = _f32(torch.cat([b.film.proj.bias for b in net.blocks]))
        self.w_time = film_w[:, :td].detach().clone()                           # the torch time part's
        C, nb_ = net.channels, len(net.blocks)
        norms = [b.norm for b in net.blocks]
        ones, zeros = torch.ones(nb_, C), torch.zeros(nb_, C)
        self.norm_w = _f32(torch.stack([n.weight for n in norms]) if norms[0].affine else ones)
        self.norm_b = _f32(torch.stack([n.bias for n in norms]) if norms[0].affine else zeros)
        self.groups, self.eps = norms[0].num_groups, float(norms[0].eps)
        self.inp_w, self.inp_b = _f32(net.inp.weight.squeeze(-1).t()), _f32(net.inp.bias)
        k = net.blocks[0].conv.kernel_size[0]
        # conv weight (O, C, k) -> rows [j * C + c] of (k C, O): the im2col layout of ``rows.im2col_rows``
        self.conv_w = np.stack([_f32(b.conv.weight.permute(2, 1, 0).reshape(k * C, C)) for b in net.blocks])
        self.conv_b = np.stack([_f32(b.conv.bias) for b in net.blocks])
        self.dilation = np.array([b.conv.dilation[0] for b in net.blocks], np.int64)
        self.kernel = int(k)
        self.out_w = np.stack([_f32(b.out.weight.squeeze(-1).t()) for b in net.blocks])
        self.out_b = np.stack([_f32(b.out.bias) for b in net.blocks])
        norm, _, head = net.head
        self.head_norm_w = _f32(norm.weight) if norm.affine else np.ones(C, np.float32)
        self.head_norm_b = _f32(norm.bias) if norm.affine else np.zeros(C, np.float32)
        self.head_groups, self.head_eps = norm.num_groups, float(norm.eps)
        self.head_w, self.head_b = _f32(head.weight.squeeze(-1).t()), _f32(head.bias)
        self.time_parts: dict[float, np.ndarray] = {}

    def time_part(self, net, t: torch.Tensor) -> np.ndarray:
        """FiLM's time part W_time SiLU(time(t)) (rows, n_blocks * 2C) by the torch code, once per time
        value when every row shares one; (1, .) then."""
        if t.dim() == 1 and t.shape[0] >= 1 and (t.stride(0) == 0 or bool((t == t[0]).all())):
            key = float(t[0])
            out = self.time_parts.get(key)
            if out is None:
                if len(self.time_parts) > 64:        # a schedule repeats a few; anything else is bounded
                    self.time_parts.clear()
                out = self.time_parts[key] = _f32(net.z_act(net.time(t[:1])) @ self.w_time.t())
            return out
        return _f32(net.z_act(net.time(t)) @ self.w_time.t())


def weights_key(params) -> tuple:
    """What says the parameters are unchanged: each one's storage and version counter (which every
    in-place write bumps: an optimiser step, ``load_state_dict``; ``.to()`` moves the storage)."""
    return tuple((p.data_ptr(), p._version) for p in params)


def fused_weights(net) -> FusedWeights:
    """The network's ``FusedWeights``, copied again when a parameter changed since the last copy.
    The network's parameters are listed once while no parameter or submodule has been registered
    anywhere since (``registrations``: a module assigned a new parameter is listed again)."""
    w = getattr(net, "_fused_weights", None)
    if w is None or w.registrations != registrations() or w.key != weights_key(w.params):
        w = FusedWeights(net)
        object.__setattr__(net, "_fused_weights", w)     # a plain attribute, not a module or state
    return w


def scene_rows(scene_f: Scene) -> tuple:
    """A torch scene batched over B -> the float64 arrays and counts ``_sdf_grad_row`` reads (the
    values of the torch path's ``sdf._stacked``, which the encoder reads in float32 too)."""
    from ..geometry.sdf import _stacked
    arrs = _stacked(scene_f, scene_f.sphere_centers)
    f64 = tuple(np.ascontiguousarray(a.detach().numpy(), dtype=np.float64) for a in arrs[:5])
    return f64 + tuple(np.ascontiguousarray(a.numpy(), dtype=np.int64) for a in arrs[5:])


def fused_context(net, scene_f: Scene, query: torch.Tensor):
    """(the weights, the scene arrays, FiLM's query-and-scene part (B, n_blocks * 2C) with its bias)
    for one sampling call; ``DilatedTCN.fused_context`` memoises it per call (the weights do not
    change inside it: ``scene_memo``)."""
    w = fused_weights(net)
    arrs = scene_rows(scene_f)
    q = _f32(query) if w.has_query else np.zeros((arrs[1].shape[0], 0), np.float32)
    ctx = _context(*arrs, q, w.has_query, w.enc_w, w.enc_b, w.query_w, w.query_b, w.film_rest, w.film_bias)
    return w, arrs, ctx


def fused_field_reason(frame, net, x_t: torch.Tensor, t: torch.Tensor) -> str:
    """Why ``fused_field`` does not apply to this field call ('' when it does): the frame must be
    ``Reduced`` on the point mass and the network a ``DilatedTCN`` that ``fused_reason`` takes."""
    from ..frames.base import Conditioning
    from ..frames.reduced import Reduced
    if type(frame) is not Reduced or type(frame.space) is not Euclidean3:
        return f"frame {type(frame).__name__} on {frame.space!r}, not Reduced on the point mass"
    if not callable(getattr(net, "fused_frame_context", None)):           # DilatedTCN's
        return f"network {type(net).__name__} has no fused path"
    return fused_reason(net, x_t, t, Conditioning(t, None))


def fused_frame_context(net, scene: Scene, start: torch.Tensor, goal: torch.Tensor):
    """(weights, the frame scene's arrays, FiLM's context, R, m) of one sampling call on the
    ``Reduced`` frame: the query checked as ``query_frame`` checks it, R, m, l and the scene in the
    frame by the kernels (float32, as the torch frame computes them), then ``fused_context``'s
    encoder and FiLM on them; ``DilatedTCN.fused_frame_context`` memoises it per call."""
    from ..geometry.sdf import _stacked
    from ..geometry.validate import check_query
    check_query(start, goal)
    w = fused_weights(net)
    R, m, l = _query_frame(_f32(start), _f32(goal))
    sc, sr, bc, bh, br, ns, nbx = _stacked(scene, start)
    sc_f, bc_f, br_f = _scene_to_frame(_f32(sc), _f32(bc), _f32(br), R, m)
    f64 = [np.ascontiguousarray(a, dtype=np.float64) for a in (sc_f, _f32(sr), bc_f, _f32(bh), br_f)]
    arrs = tuple(f64) + tuple(np.ascontiguousarray(a.numpy(), dtype=np.int64) for a in (ns, nbx))
    q = l[:, None] if w.has_query else np.zeros((l.shape[0], 0), np.float32)
    ctx = _context(*arrs, q, w.has_query, w.enc_w, w.enc_b, w.query_w, w.query_b, w.film_rest, w.film_bias)
    return w, arrs, ctx, R, m


def fused_field(net, x_t: torch.Tensor, t: torch.Tensor, scene: Scene, start: torch.Tensor,
                goal: torch.Tensor) -> torch.Tensor:
    """``VelocityField.forward`` on the ``Reduced`` frame (world x_t (B, N, 3) -> world velocities)
    by the kernels: the frame's context once per sampling call, then one call a step that maps the
    waypoints into the frame, runs ``_trunk`` and turns the velocities back by R^T."""
    w, arrs, ctx, R, m = net.fused_frame_context(scene, start, goal)
    out = _field(_f32(x_t), R, m, waypoint_tau(x_t.shape[1]), w.time_part(net, t), ctx, *arrs,
                 net.local_geometry, w.norm_w, w.norm_b, w.groups, w.eps, w.inp_w, w.inp_b, w.conv_w,
                 w.conv_b, w.dilation, w.kernel, w.out_w, w.out_b, w.head_norm_w, w.head_norm_b,
                 w.head_groups, w.head_eps, w.head_w, w.head_b)
    return torch.from_numpy(out)


_TAU: dict[int, np.ndarray] = {}


def waypoint_tau(n: int) -> np.ndarray:
    """``tcn.waypoint_index``'s float32 values i / (n - 1), by torch's linspace, once per n."""
    if n not in _TAU:
        _TAU[n] = _f32(torch.linspace(0, 1, n, dtype=torch.float32))
    return _TAU[n]


def fused_forward(net, x_f: torch.Tensor, t: torch.Tensor, scene_f: Scene, cond) -> torch.Tensor:
    """``DilatedTCN.forward`` (no grad, float32, CPU, at most ``fused_rows`` rows) by the kernels."""
    w, arrs, ctx = net.fused_context(scene_f, cond.query)
    out = _trunk(_f32(x_f), waypoint_tau(x_f.shape[1]), w.time_part(net, t), ctx, *arrs, net.local_geometry,
                 w.norm_w, w.norm_b, w.groups, w.eps, w.inp_w, w.inp_b, w.conv_w, w.conv_b, w.dilation,
                 w.kernel, w.out_w, w.out_b, w.head_norm_w, w.head_norm_b, w.head_groups, w.head_eps,
                 w.head_w, w.head_b)
    return torch.from_numpy(out)


# ---------------------------------------------------------------------------- kernels
@nb.njit(**_JIT)
def _query_frame(s, g):
    """``geometry.frames.query_frame`` in float32: s, g (B, 3) -> R (B, 3, 3) (rows u, n, u x n),
    m (B, 3), l (B,)."""
    B = s.shape[0]
    R = np.empty((B, 3, 3), np.float32)
    m = np.empty((B, 3), np.float32)
    l = np.empty(B, np.float32)
    half = np.float32(0.5)
    for b in range(B):
        d = np.empty(3, np.float32)
        for j in range(3):
            m[b, j] = half * (s[b, j] + g[b, j])
            d[j] = g[b, j] - s[b, j]
        l[b] = np.float32(math.sqrt(np.float64(d[0]) ** 2 + np.float64(d[1]) ** 2 + np.float64(d[2]) ** 2))
        u = d / l[b]
        k = 0                                           # the least-aligned axis, the first on ties
        for j in (1, 2):
            if abs(u[j]) < abs(u[k]):
                k = j
        e = np.zeros(3, np.float32)
        e[k] = 1.0
        n = np.array([u[1] * e[2] - u[2] * e[1], u[2] * e[0] - u[0] * e[2], u[0] * e[1] - u[1] * e[0]])
        n = n / np.float32(math.sqrt(np.float64(n[0]) ** 2 + np.float64(n[1]) ** 2 + np.float64(n[2]) ** 2))
        R[b, 0] = u
        R[b, 1] = n
        R[b, 2, 0] = u[1] * n[2] - u[2] * n[1]
        R[b, 2, 1] = u[2] * n[0] - u[0] * n[2]
        R[b, 2, 2] = u[0] * n[1] - u[1] * n[0]
    return R, m, l


@nb.njit(**_JIT)
def _scene_to_frame(sc, bc, br, R, m):
    """``geometry.frames.scene_to_frame`` in float32: centres p -> R (p - m), box rotations R Q."""
    B = R.shape[0]
    sc_f, bc_f, br_f = np.empty_like(sc), np.empty_like(bc), np.empty_like(br)
    for b in range(B):
        for c, out in ((sc, sc_f), (bc, bc_f)):
            for i in range(c.shape[1]):
                for r in range(3):
                    acc = np.float32(0.0)
                    for j in range(3):
                        acc += R[b, r, j] * (c[b, i, j] - m[b, j])
                    out[b, i, r] = acc
        for i in range(br.shape[1]):
            for r in range(3):
                for q in range(3):
                    acc = np.float32(0.0)
                    for j in range(3):
                        acc += R[b, r, j] * br[b, i, j, q]
                    br_f[b, i, r, q] = acc
    return sc_f, bc_f, br_f


@nb.njit(**_JIT)
def _field(x, R, m, tau, time_part, ctx, sc, sr, bc, bh, br, ns, nbx, local_geometry, norm_w, norm_b, groups,
           eps, inp_w, inp_b, conv_w, conv_b, dilation, kernel, out_w, out_b, head_norm_w, head_norm_b,
           head_groups, head_eps, head_w, head_b):
    """World waypoints x (B, N, 3) -> world velocities: R (x - m), ``_trunk``, then R^T v_f."""
    B, N = x.shape[0], x.shape[1]
    x_f = np.empty_like(x)
    for b in range(B):
        for i in range(N):
            for r in range(3):
                acc = np.float32(0.0)
                for j in range(3):
                    acc += R[b, r, j] * (x[b, i, j] - m[b, j])
                x_f[b, i, r] = acc
    v_f = _trunk(x_f, tau, time_part, ctx, sc, sr, bc, bh, br, ns, nbx, local_geometry, norm_w, norm_b,
                 groups, eps, inp_w, inp_b, conv_w, conv_b, dilation, kernel, out_w, out_b, head_norm_w,
                 head_norm_b, head_groups, head_eps, head_w, head_b)
    v = np.empty_like(v_f)
    for b in range(B):
        for i in range(N):
            for r in range(3):
                acc = np.float32(0.0)
                for j in range(3):
                    acc += R[b, j, r] * v_f[b, i, j]
                v[b, i, r] = acc
    return v


@nb.njit(**_JIT)
def _silu(x):
    """float32 SiLU x / (1 + exp(-x)) in float32 (expf: about half float64's exp's time, and a
    trunk evaluates some 25 000 of them), within a few float32 ulps of torch's."""
    v = np.float32(x)
    return v / (np.float32(1.0) + math.exp(-v))


@nb.njit(**_JIT)
def _linear(x, wt, b, out):
    """out (M, O) = x (M, K) @ wt (K, O) + b in float32: BLAS's sgemm (``np.dot``) from K 32 or
    below 8 outputs, where it is about twice this loop's rate at these sizes; the loop below that
    (the input projection's 8 features, the encoder's 18), where sgemm's set-up costs more."""
    M, K = x.shape
    O = wt.shape[1]
    if K >= 32 or O < 8:
        np.dot(x, wt, out)
        for m in range(M):
            for o in range(O):
                out[m, o] += b[o]
        return
    acc = np.empty((4, O), np.float32)
    m = 0
    while m + 4 <= M:
        for r in range(4):
            for o in range(O):
                acc[r, o] = b[o]
        for k in range(K):
            v0, v1, v2, v3 = x[m, k], x[m + 1, k], x[m + 2, k], x[m + 3, k]
            for o in range(O):
                w = wt[k, o]
                acc[0, o] += v0 * w
                acc[1, o] += v1 * w
                acc[2, o] += v2 * w
                acc[3, o] += v3 * w
        for r in range(4):
            for o in range(O):
                out[m + r, o] = acc[r, o]
        m += 4
    for r in range(m, M):
        for o in range(O):
            acc[0, o] = b[o]
        for k in range(K):
            v = x[r, k]
            for o in range(O):
                acc[0, o] += v * wt[k, o]
        for o in range(O):
            out[r, o] = acc[0, o]


@nb.njit(**_JIT)
def _silu_inplace(x):
    f = x.reshape(-1)
    for i in range(f.size):
        f[i] = _silu(f[i])


@nb.njit(**_JIT)
def _context(sc, sr, bc, bh, br, ns, nbx, q, has_query, enc_w, enc_b, query_w, query_b, film_rest,
             film_bias):
    """Per row e: the masked max of the encoder's MLP over the real obstacles (``pointnet``), the
    query's embedding, and film_bias + SiLU([query embedding, code]) @ film_rest."""
    E = sr.shape[0]
    n_enc = len(enc_w)
    code_dim = enc_b[n_enc - 1].shape[0]
    qd = query_b[len(query_b) - 1].shape[0] if has_query else 0
    out = np.empty((E, film_bias.shape[0]), np.float32)
    rest = np.empty((1, qd + code_dim), np.float32)
    for e in range(E):
        n_real = ns[e] + nbx[e]
        code = np.zeros(code_dim, np.float32)
        if n_real:
            h = np.zeros((n_real, 18), np.float32)
            for i in range(ns[e]):
                for j in range(3):
                    h[i, j] = sc[e, i, j]
                h[i, 3] = sr[e, i]
                h[i, 16] = 1.0
            for i in range(nbx[e]):
                r = ns[e] + i
                for j in range(3):
                    h[r, j] = bc[e, i, j]
                    h[r, 4 + j] = bh[e, i, j]
                    for c in range(3):
                        h[r, 7 + 3 * j + c] = br[e, i, j, c]
                h[r, 17] = 1.0
            for li in range(n_enc):
                nxt = np.empty((n_real, enc_b[li].shape[0]), np.float32)
                _linear(h, enc_w[li], enc_b[li], nxt)
                if li < n_enc - 1:
                    _silu_inplace(nxt)
                h = nxt
            for c in range(code_dim):
                best = h[0, c]
                for i in range(1, n_real):
                    best = max(best, h[i, c])
                code[c] = best
        if has_query:
            z = q[e:e + 1]
            for li in range(len(query_w)):
                nxt = np.empty((1, query_b[li].shape[0]), np.float32)
                _linear(z, query_w[li], query_b[li], nxt)
                if li < len(query_w) - 1:
                    _silu_inplace(nxt)
                z = nxt
            rest[0, :qd] = z[0]
        rest[0, qd:] = code
        _silu_inplace(rest)
        _linear(rest, film_rest, film_bias, out[e:e + 1])
    return out


@nb.njit(**_JIT)
def _group_norm(h, lo, hi, groups, eps, scale, shift, act, out):
    """Rows h[lo:hi] (one sample's waypoints) normalised per channel group (biased variance in
    float64), times scale plus shift per channel (float32, as ``addcmul``), SiLU'd when act."""
    C = h.shape[1]
    cg = C // groups
    n = (hi - lo) * cg
    for g in range(groups):
        s = 0.0
        for r in range(lo, hi):
            for c in range(g * cg, (g + 1) * cg):
                s += h[r, c]
        mean = s / n
        v = 0.0
        for r in range(lo, hi):
            for c in range(g * cg, (g + 1) * cg):
                d = h[r, c] - mean
                v += d * d
        rstd = 1.0 / math.sqrt(v / n + eps)
        for r in range(lo, hi):
            for c in range(g * cg, (g + 1) * cg):
                y = shift[c] + np.float32((h[r, c] - mean) * rstd) * scale[c]
                out[r, c] = _silu(y) if act else y


@nb.njit(**_JIT)
def _trunk(x, tau, time_part, ctx, sc, sr, bc, bh, br, ns, nbx, local_geometry, norm_w, norm_b, groups, eps,
           inp_w, inp_b, conv_w, conv_b, dilation, kernel, out_w, out_b, head_norm_w, head_norm_b,
           head_groups, head_eps, head_w, head_b):
    """x (B, N, 3) frame waypoints -> velocities (B, N, 3): ``tcn.network_forward`` on the rows."""
    B, N = x.shape[0], x.shape[1]
    C = inp_b.shape[0]
    nblk = conv_b.shape[0]
    M = B * N
    feats = np.zeros((M, inp_w.shape[0]), np.float32)
    for b in range(B):
        for i in range(N):
            r = b * N + i
            for j in range(3):
                feats[r, j] = x[b, i, j]
            feats[r, 3] = tau[i]
    if local_geometry:
        P = np.empty((B, N, 3))
        for b in range(B):
            for i in range(N):
                for j in range(3):
                    P[b, i, j] = x[b, i, j]
        d = np.empty((B, N))
        g = np.empty((B, N, 3))
        for b in range(B):
            _sdf_grad_row(P, b, sc, sr, bc, bh, br, ns, nbx, d, g)
        for b in range(B):
            for i in range(N):
                r = b * N + i
                feats[r, 4] = min(max(np.float32(d[b, i]), np.float32(-1.0)), np.float32(1.0))
                for j in range(3):
                    feats[r, 5 + j] = np.float32(g[b, i, j])
    h = np.empty((M, C), np.float32)
    _linear(feats, inp_w, inp_b, h)
    # every block's (scale, shift): (1 + gamma) w and beta + (1 + gamma) b (``film.fold_norm_film``)
    scale = np.empty((B, nblk, C), np.float32)
    shift = np.empty((B, nblk, C), np.float32)
    for b in range(B):
        tp = time_part[b if time_part.shape[0] > 1 else 0]
        for k in range(nblk):
            for c in range(C):
                gamma = ctx[b, k * 2 * C + c] + tp[k * 2 * C + c]
                beta = ctx[b, k * 2 * C + C + c] + tp[k * 2 * C + C + c]
                g1 = np.float32(1.0) + gamma
                scale[b, k, c] = g1 * norm_w[k, c]
                shift[b, k, c] = beta + g1 * norm_b[k, c]
    cols = np.zeros((M, kernel * C), np.float32)        # im2col: the k dilated shifts side by side
    conv = np.empty((M, C), np.float32)
    act = np.empty((M, C), np.float32)
    res = np.empty((M, C), np.float32)
    half = (kernel - 1) // 2
    for k in range(nblk):
        dil = dilation[k]
        for b in range(B):
            for i in range(N):
                r = b * N + i
                for j in range(kernel):
                    src = i + (j - half) * dil
                    if 0 <= src < N:
                        cols[r, j * C:(j + 1) * C] = h[b * N + src]
                    else:
                        cols[r, j * C:(j + 1) * C] = 0.0
        _linear(cols, conv_w[k], conv_b[k], conv)
        for b in range(B):
            _group_norm(conv, b * N, (b + 1) * N, groups, eps, scale[b, k], shift[b, k], True, act)
        _linear(act, out_w[k], out_b[k], res)
        for r in range(M):
            for o in range(C):
                h[r, o] += res[r, o]
    for b in range(B):
        _group_norm(h, b * N, (b + 1) * N, head_groups, head_eps, head_norm_w, head_norm_b, True, act)
    out = np.empty((M, head_b.shape[0]), np.float32)
    _linear(act, head_w, head_b, out)
    return out.reshape(B, N, head_b.shape[0])

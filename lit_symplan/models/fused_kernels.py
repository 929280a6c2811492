"""The numba kernels of ``models.fused_tcn`` (imported on its first fused call, so that importing
the package does not import numba): the query frame and the scene in it, the obstacle encoder and
FiLM's context, and the trunk's steps."""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..geometry.compiled import _sdf_grad_rows_serial

# "contract": a product and a sum may fuse into one FMA (as BLAS does); no other reordering
_JIT = dict(cache=True, fastmath={"contract"}, error_model="numpy")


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
def _points_to_frame(p, R, m, out):
    """Points p (B, n, 3) -> out[b] = R[b] (p[b] - m[b]) in float32 (waypoints and obstacle centres)."""
    for b in range(p.shape[0]):
        for i in range(p.shape[1]):
            for r in range(3):
                acc = np.float32(0.0)
                for j in range(3):
                    acc += R[b, r, j] * (p[b, i, j] - m[b, j])
                out[b, i, r] = acc


@nb.njit(**_JIT)
def _scene_to_frame(sc, bc, br, R, m):
    """``geometry.frames.scene_to_frame`` in float32: centres p -> R (p - m), box rotations R Q."""
    B = R.shape[0]
    sc_f, bc_f, br_f = np.empty_like(sc), np.empty_like(bc), np.empty_like(br)
    _points_to_frame(sc, R, m, sc_f)
    _points_to_frame(bc, R, m, bc_f)
    for b in range(B):
        for i in range(br.shape[1]):
            for r in range(3):
                for q in range(3):
                    acc = np.float32(0.0)
                    for j in range(3):
                        acc += R[b, r, j] * br[b, i, j, q]
                    br_f[b, i, r, q] = acc
    return sc_f, bc_f, br_f


@nb.njit(**_JIT)
def _prior(s, g, noise, basis, std, tau):
    """``objectives.prior.sample_prior`` on the point mass in float32: the line (1 - tau) s + tau g
    plus std times the noise (white (B, N, 3), or the bridge basis (N, K) times (B, K, 3)), pinned."""
    B, N = s.shape[0], tau.shape[0]
    K = basis.shape[1]
    x = np.empty((B, N, 3), np.float32)
    one = np.float32(1.0)
    for b in range(B):
        for i in range(N):
            for d in range(3):
                line = (one - tau[i]) * s[b, d] + tau[i] * g[b, d]
                if K:
                    e = np.float32(0.0)
                    for k in range(K):
                        e += basis[i, k] * noise[b, k, d]
                else:
                    e = noise[b, i, d]
                x[b, i, d] = line + std * e
    _pin(x, s, g)
    return x


@nb.njit(**_JIT)
def _euler(x, v, dt, s, g):
    """One Euler step x + dt v on the point mass in float32, the ends pinned."""
    B, N = x.shape[0], x.shape[1]
    out = np.empty_like(x)
    for b in range(B):
        for i in range(N):
            for d in range(3):
                out[b, i, d] = x[b, i, d] + dt * v[b, i, d]
    _pin(out, s, g)
    return out


@nb.njit(**_JIT)
def _pin(x, s, g):
    """The ends of paths x (B, N, 3) set to start s and goal g (B, 3), in place."""
    N = x.shape[1]
    for b in range(x.shape[0]):
        for d in range(3):
            x[b, 0, d] = s[b, d]
            x[b, N - 1, d] = g[b, d]


@nb.njit(**_JIT)
def _field(x, R, m, tau, time_part, ctx, sc, sr, bc, bh, br, ns, nbx, local_geometry, norm_w, norm_b, groups,
           eps, inp_w, inp_b, conv_w, conv_b, dilation, kernel, out_w, out_b, head_norm_w, head_norm_b,
           head_groups, head_eps, head_w, head_b):
    """World waypoints x (B, N, 3) -> world velocities: R (x - m), ``_trunk``, then R^T v_f."""
    B, N = x.shape[0], x.shape[1]
    x_f = np.empty_like(x)
    _points_to_frame(x, R, m, x_f)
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
def _frame_context(s, g, sc, sr, bc, bh, br, ns, nbx, has_query, enc_w, enc_b, query_w, query_b, film_rest,
                   film_bias):
    """One sampling call's context on the ``Reduced`` frame: R, m, l of the queries s, g (B, 3),
    the scene rows (float32, ``sdf._stacked``'s layout) in their frames as the float64 arrays the
    sdf reads, and ``_context`` on them with the query feature l."""
    R, m, l = _query_frame(s, g)
    sc_f, bc_f, br_f = _scene_to_frame(sc, bc, br, R, m)
    q = l.reshape(-1, 1) if has_query else np.zeros((s.shape[0], 0), np.float32)
    arrs = (sc_f.astype(np.float64), sr.astype(np.float64), bc_f.astype(np.float64), bh.astype(np.float64),
            br_f.astype(np.float64))
    ctx = _context(arrs[0], arrs[1], arrs[2], arrs[3], arrs[4], ns, nbx, q, has_query, enc_w, enc_b, query_w,
                   query_b, film_rest, film_bias)
    return R, m, arrs, ctx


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
        d, g = _sdf_grad_rows_serial(P, sc, sr, bc, bh, br, ns, nbx)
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

"""Dense collision check of Panda joint-space paths against the exact scene SDF (numba).

Clearance of one configuration q (7,): forward kinematics (``panda.fk_frames``) places the
cover's sphere centres c_s(q) (``panda_spheres``), and

    clearance(q) = min( min_{s moving} sdf(c_s(q)) - r_s ,  min_{(a,b) self pairs} |c_a - c_b| - r_a - r_b ,
                        wrist(q6, q7) )

with ``sdf_point`` the project's exact sphere/box SDF and ``wrist`` the lower bound on the mesh
judge's distance of link 5 and the wrist from its (q6, q7) table (``wrist_table.wrist_term``; that
pair of bodies has no sphere pairs). Negative is exactly "collides".

The dense check of a path bounds how far any sphere moves between two checked samples. Along
a joint-space segment q(t) = a + t (b - a), joint j turns by |b_j - a_j| t, and centre s is at
most reach[s, j] from joint j's axis (``PandaSpheres.reach``: the sum of the fixed offsets on the
chain between them, read from the URDF), so

    |c_s(t) - c_s(t')| <= D |t - t'|,      D = max_s  sum_j reach[s, j] |b_j - a_j| .

Segment i is split into n_i = max(1, ceil(D_i / spacing)) equal steps of t: no sphere centre
(hence no point of its surface) moves more than ``spacing`` between samples, the same
guarantee as the point mass's 0.01 polyline check. The minimum over those sub-steps is found
without measuring every term at every sub-step (``pruned_clearance``): a term (a sphere against an
obstacle, a self pair) measured at value d stays at least d minus the moves of its spheres since,
bounded per sub-step by reach[s] |b - a| / n_i (the wrist term: by its Lipschitz bound rho6 |b6 - a6|
/ n_i + rho7 |b7 - a7| / n_i), so it is measured again only once that bound falls below the running
minimum; on the arm's guided samples that left ~15 sphere-obstacle and ~19 self-pair terms of
1,554 and 547 per sub-step (547 before the wrist table took the pair-only spheres' place; 459
now), and forward kinematics the rest of the cost. The
value is the full minimum (tested against measuring every term). ``segment_free`` is the continuous
version for the planner (conservative advancement sphere by sphere: sdf is 1-Lipschitz, so
sphere s cannot touch an obstacle before its clearance / v_s has passed, v_s = sum_j
reach[s, j] |b_j - a_j|, a self pair not before its distance / (v_a + v_b), the wrist term not
before its value / (rho6 |b6 - a6| + rho7 |b7 - a7|)).

A path that leaves the joint limits at a waypoint has negative clearance too (at most minus its
largest violation, in radians); the limits are a box, so segments between waypoints inside it
stay inside. The ``rho`` of the other spaces has no role here (the spheres carry their own radii).
"""
from __future__ import annotations

import functools
import math

import numba as nb
import numpy as np

from ..constants import SPACING
from .compiled import batched_scene_arrays, box_distance, sdf_point, sphere_distance
from .panda import N_JOINTS, fk_frames, panda
from .panda_spheres import panda_spheres
from .scene import Scene
from .wrist_table import wrist_speed, wrist_table, wrist_term

_JIT = dict(cache=True, fastmath=False)


@functools.cache
def arm_arrays() -> tuple:
    """(parent, static, kind, qindex, axis, held, frame, centre, radius, moving, pairs, wtab, wpar, reach):
    the robot's argument tail of the kernels below (wtab, wpar: the wrist table and its parameters,
    ``wrist_table.wrist_term``; an empty wtab (0, 0) leaves that term out)."""
    s, w = panda_spheres(), wrist_table()
    return panda().kernel_args + (s.frame, s.centre, s.radius, s.moving.astype(np.bool_),
                                  np.ascontiguousarray(s.self_pairs), w.table, w.params,
                                  np.ascontiguousarray(s.reach))


@functools.cache
def arm_groups() -> tuple:
    """(group (S,), gframe (G,), gcentre (G, 3), gradius (G,)): the cover's spheres in groups of one
    frame and one ``moving`` flag (rigid sets), each with a local centre (the mean of its spheres'
    centres) and a radius containing its spheres (max |c_s - centre| + r_s), so a group's sphere s
    is at sdf(c_s) - r_s >= sdf(centre) - radius (sdf is 1-Lipschitz): what the cost kernels
    (``arm_jacobian``) cull obstacles with."""
    s = panda_spheres()
    keys = sorted(set(zip(s.frame.tolist(), s.moving.tolist())))
    index = {k: g for g, k in enumerate(keys)}
    group = np.array([index[k] for k in zip(s.frame.tolist(), s.moving.tolist())], np.int64)
    gframe = np.array([k[0] for k in keys], np.int64)
    gcentre = np.stack([s.centre[group == g].mean(axis=0) for g in range(len(keys))])
    gradius = np.array([(np.linalg.norm(s.centre[group == g] - gcentre[g], axis=1)
                         + s.radius[group == g]).max() for g in range(len(keys))])
    return group, gframe, np.ascontiguousarray(gcentre), gradius


@nb.njit(**_JIT)
def sphere_centres(q, parent, static, kind, qindex, axis, held, frame, centre, T, W):
    """W (S, 3) <- world sphere centres at q (7,); T (F, 4, 4) is scratch."""
    fk_frames(q, parent, static, kind, qindex, axis, held, T)
    for s in range(frame.shape[0]):
        f = frame[s]
        for i in range(3):
            W[s, i] = (T[f, i, 0] * centre[s, 0] + T[f, i, 1] * centre[s, 1] + T[f, i, 2] * centre[s, 2]
                       + T[f, i, 3])


@nb.njit(parallel=True, **_JIT)
def batch_sphere_centres(Q, parent, static, kind, qindex, axis, held, frame, centre, keep):
    """Q (M, 7) -> (M, len(keep), 3): the world centres of the cover's spheres ``keep`` at each q."""
    out = np.empty((Q.shape[0], keep.shape[0], 3))
    for m in nb.prange(Q.shape[0]):
        T = np.empty((parent.shape[0], 4, 4))
        W = np.empty((frame.shape[0], 3))
        sphere_centres(Q[m], parent, static, kind, qindex, axis, held, frame, centre, T, W)
        for k in range(keep.shape[0]):
            out[m, k] = W[keep[k]]
    return out


def moving_sphere_centres(q) -> np.ndarray:
    """Configurations (..., 7) -> (..., S, 3): the world centres of the S spheres that move with the
    arm (the fixed base's are left out, as in the scene check). No limit check: frame coordinates
    (q1 shifted by the base-yaw frame) are numbers, not configurations."""
    Q = np.ascontiguousarray(np.asarray(q, np.float64).reshape(-1, N_JOINTS))
    s = panda_spheres()
    keep = np.flatnonzero(s.moving).astype(np.int64)
    out = batch_sphere_centres(Q, *panda().kernel_args, s.frame, s.centre, keep)
    return out.reshape(*np.shape(q)[:-1], len(keep), 3)


@nb.njit(**_JIT)
def centres_clearance(W, radius, moving, pairs, sc, sr, bc, bh, br, ns, nbx, slack):
    """The smallest of sdf(c_s) - r_s over the moving spheres and |c_a - c_b| - r_a - r_b over the
    self pairs, at sphere centres W (S, 3); each sphere's ``slack`` (S,) added to its terms, or none
    (None: numba compiles that case without the additions)."""
    best = np.inf
    for s in range(W.shape[0]):
        if moving[s]:
            d = sdf_point(W[s, 0], W[s, 1], W[s, 2], sc, sr, bc, bh, br, ns, nbx) - radius[s]
            if slack is not None:
                d += slack[s]
            if d < best:
                best = d
    for p in range(pairs.shape[0]):
        a, b = pairs[p, 0], pairs[p, 1]
        dx, dy, dz = W[a, 0] - W[b, 0], W[a, 1] - W[b, 1], W[a, 2] - W[b, 2]
        d = math.sqrt(dx * dx + dy * dy + dz * dz) - radius[a] - radius[b]
        if slack is not None:
            d += slack[a] + slack[b]
        if d < best:
            best = d
    return best


@nb.njit(**_JIT)
def config_clearance(q, parent, static, kind, qindex, axis, held, frame, centre, radius, moving, pairs,
                     wtab, wpar, reach, sc, sr, bc, bh, br, ns, nbx, T, W):
    """clearance(q) of the module docstring for one configuration q (7,)."""
    sphere_centres(q, parent, static, kind, qindex, axis, held, frame, centre, T, W)
    return min(centres_clearance(W, radius, moving, pairs, sc, sr, bc, bh, br, ns, nbx, None),
               wrist_term(q, wtab, wpar))


@nb.njit(**_JIT)
def obstacle_distance(x, y, z, sc, sr, bc, bh, br, ns, o):
    """The exact distance of the point to obstacle o of a scene (o < ns: sphere o, else box o - ns)."""
    if o < ns:
        return sphere_distance(x, y, z, sc, sr, o)
    return box_distance(x, y, z, bc, bh, br, o - ns)



@nb.njit(**_JIT)
def group_centres(T, gframe, gcentre, C):
    """C (G, 3) <- the world centres of the sphere groups (``arm_groups``) from the frames T."""
    for g in range(gframe.shape[0]):
        f = gframe[g]
        for i in range(3):
            C[g, i] = (T[f, i, 0] * gcentre[g, 0] + T[f, i, 1] * gcentre[g, 1] + T[f, i, 2] * gcentre[g, 2]
                       + T[f, i, 3])

#: a bound must clear the running minimum by this much before its term is skipped: far above the
#: bounds' rounding (sums of ~1e3 moves of ~1e-2 m), so a skipped term is above it in floating point too
_SKIP_SLACK = 1e-9


@nb.njit(**_JIT)
def pruned_clearance(q, best, moved, base, low, pbase, wst, parent, static, kind, qindex, axis, held, frame,
                     centre, radius, moving, pairs, wtab, wpar, sc, sr, bc, bh, br, ns, nbx, T, W):
    """min(best, clearance(q)) measuring only the terms that can be below ``best``.

    moved (S,): the most each sphere centre can have moved since the path began (the sum of the
    sub-steps' motion bounds, module docstring). Each term keeps the value it had when last
    measured plus the ``moved`` of its spheres then: base (S, O) for sphere s and obstacle o, pbase
    (P,) for the self pairs, wst (2,) for the wrist term (its base, and its own ``moved``: the sum
    of its Lipschitz bounds); the term now is at least base - moved (pairs: minus both spheres'),
    since sdf is 1-Lipschitz and a pair's distance shrinks at most by both moves. low (S,) is
    min_o base[s, o] (sphere s is skipped whole while low[s] - moved[s] clears ``best``). A term
    is measured again only when its bound falls below ``best``, so every term left out is above
    the running minimum: the result is the full check's minimum."""
    fk = False
    n_obs = ns + nbx
    for s in range(frame.shape[0]):
        if moving[s] and low[s] - moved[s] - _SKIP_SLACK < best:
            lo = np.inf
            for o in range(n_obs):
                if base[s, o] - moved[s] - _SKIP_SLACK < best:
                    if not fk:
                        sphere_centres(q, parent, static, kind, qindex, axis, held, frame, centre, T, W)
                        fk = True
                    d = obstacle_distance(W[s, 0], W[s, 1], W[s, 2], sc, sr, bc, bh, br, ns, o) - radius[s]
                    base[s, o] = d + moved[s]
                    if d < best:
                        best = d
                lo = min(lo, base[s, o])
            low[s] = lo
    for p in range(pairs.shape[0]):
        a, b = pairs[p, 0], pairs[p, 1]
        if pbase[p] - moved[a] - moved[b] - _SKIP_SLACK < best:
            if not fk:
                sphere_centres(q, parent, static, kind, qindex, axis, held, frame, centre, T, W)
                fk = True
            dx, dy, dz = W[a, 0] - W[b, 0], W[a, 1] - W[b, 1], W[a, 2] - W[b, 2]
            d = math.sqrt(dx * dx + dy * dy + dz * dz) - radius[a] - radius[b]
            pbase[p] = d + moved[a] + moved[b]
            if d < best:
                best = d
    if wst[0] - wst[1] - _SKIP_SLACK < best:
        d = wrist_term(q, wtab, wpar)
        wst[0] = d + wst[1]
        if d < best:
            best = d
    return best


@nb.njit(**_JIT)
def path_clearance(path, spacing, parent, static, kind, qindex, axis, held, frame, centre, radius, moving,
                   pairs, wtab, wpar, reach, sc, sr, bc, bh, br, ns, nbx, stop_below):
    """Min clearance over the densified joint path (N, 7) (the module docstring's sub-steps, each
    configuration by ``pruned_clearance``: the same minimum as measuring every term at every
    sub-step); stops early below stop_below (then the value is only an upper bound of the minimum)."""
    S = frame.shape[0]
    T = np.empty((parent.shape[0], 4, 4))
    W = np.empty((S, 3))
    base = np.full((S, max(ns + nbx, 1)), -np.inf)        # -inf: not measured yet
    low = np.full(S, -np.inf)
    pbase = np.full(pairs.shape[0], -np.inf)
    moved = np.zeros(S)
    wst = np.array([-np.inf, 0.0])                        # the wrist term's base and moved
    v = np.empty(S)
    q = np.empty(path.shape[1])
    best = pruned_clearance(path[0], np.inf, moved, base, low, pbase, wst, parent, static, kind, qindex, axis,
                            held, frame, centre, radius, moving, pairs, wtab, wpar, sc, sr, bc, bh, br, ns,
                            nbx, T, W)
    for i in range(path.shape[0] - 1):
        a, b = path[i], path[i + 1]
        D = 0.0
        for s in range(S):                    # segment_speed's sums, kept per sphere: the same n
            v[s] = 0.0
            for j in range(reach.shape[1]):
                v[s] += reach[s, j] * abs(b[j] - a[j])
            D = max(D, v[s])
        n = max(1, int(math.ceil(D / spacing)))
        vw = wrist_speed(a, b, wpar)
        for k in range(1, n + 1):
            t = k / n
            for j in range(q.shape[0]):
                q[j] = a[j] + t * (b[j] - a[j])
            for s in range(S):
                moved[s] += v[s] / n
            wst[1] += vw / n
            best = pruned_clearance(q, best, moved, base, low, pbase, wst, parent, static, kind, qindex, axis,
                                    held, frame, centre, radius, moving, pairs, wtab, wpar, sc, sr, bc, bh,
                                    br, ns, nbx, T, W)
        if best < stop_below:
            return best
    return best


@nb.njit(parallel=True, **_JIT)
def paths_clearance(paths, env, spacing, parent, static, kind, qindex, axis, held, frame, centre, radius,
                    moving, pairs, wtab, wpar, reach, sc, sr, bc, bh, br, ns, nbx):
    """Paths (B, N, 7) (N = 1: single configurations), path b in stacked scene env[b] -> (B,)."""
    out = np.empty(paths.shape[0])
    for b in nb.prange(paths.shape[0]):
        e = env[b]
        out[b] = path_clearance(paths[b], spacing, parent, static, kind, qindex, axis, held, frame, centre,
                                radius, moving, pairs, wtab, wpar, reach, sc[e], sr[e], bc[e], bh[e], br[e],
                                ns[e], nbx[e], -np.inf)
    return out


@nb.njit(**_JIT)
def _advance(q, v, vw, margin, parent, static, kind, qindex, axis, held, frame, centre, radius, moving, pairs,
             wtab, wpar, sc, sr, bc, bh, br, ns, nbx, T, W):
    """-> (clearance(q) - margin, dt): no term can lose its margin within dt, sphere s moving
    at most v[s] per unit t (sdf is 1-Lipschitz; a pair's distance shrinks at most v_a + v_b), the
    wrist term falling at most vw per unit t."""
    sphere_centres(q, parent, static, kind, qindex, axis, held, frame, centre, T, W)
    best, dt = np.inf, np.inf
    for s in range(frame.shape[0]):
        if moving[s]:
            d = sdf_point(W[s, 0], W[s, 1], W[s, 2], sc, sr, bc, bh, br, ns, nbx) - radius[s] - margin
            best = min(best, d)
            if v[s] > 0.0:
                dt = min(dt, d / v[s])
    for p in range(pairs.shape[0]):
        a, b = pairs[p, 0], pairs[p, 1]
        dx, dy, dz = W[a, 0] - W[b, 0], W[a, 1] - W[b, 1], W[a, 2] - W[b, 2]
        d = math.sqrt(dx * dx + dy * dy + dz * dz) - radius[a] - radius[b] - margin
        best = min(best, d)
        if v[a] + v[b] > 0.0:
            dt = min(dt, d / (v[a] + v[b]))
    d = wrist_term(q, wtab, wpar) - margin
    best = min(best, d)
    if vw > 0.0:
        dt = min(dt, d / vw)
    return best, dt


@nb.njit(**_JIT)
def segment_free(a, b, margin, min_step, parent, static, kind, qindex, axis, held, frame, centre, radius,
                 moving, pairs, wtab, wpar, reach, sc, sr, bc, bh, br, ns, nbx):
    """Continuous check that clearance(a + t (b - a)) >= margin for all t in [0, 1].

    Conservative advancement sphere by sphere: centre s moves at most v_s = sum_j reach[s, j]
    |b_j - a_j| per unit t, so from t nothing touches before t + min_s (its clearance / v_s)
    (pairs: / (v_a + v_b); the wrist term: / its Lipschitz speed vw); steps below min_step / D (D =
    max(max_s v_s, vw)) are taken as min_step / D, the check's resolution near contact."""
    T = np.empty((parent.shape[0], 4, 4))
    W = np.empty((frame.shape[0], 3))
    q = np.empty(a.shape[0])
    v = np.zeros(frame.shape[0])
    for s in range(frame.shape[0]):
        for j in range(reach.shape[1]):
            v[s] += reach[s, j] * abs(b[j] - a[j])
    vw = wrist_speed(a, b, wpar) if wtab.shape[0] > 0 else 0.0
    D = max(v.max(), vw)
    t = 0.0
    while True:
        for j in range(q.shape[0]):
            q[j] = a[j] + t * (b[j] - a[j])
        c, dt = _advance(q, v, vw, margin, parent, static, kind, qindex, axis, held, frame, centre, radius,
                         moving, pairs, wtab, wpar, sc, sr, bc, bh, br, ns, nbx, T, W)
        if c < 0.0:
            return False
        if t >= 1.0 or D <= 0.0:
            return True
        t = min(1.0, t + max(dt, min_step / D))


# ---------------------------------------------------------------------------- front ends
def _joint_paths(paths) -> np.ndarray:
    P = np.ascontiguousarray(paths, dtype=np.float64)
    if P.ndim < 2 or P.shape[-1] != N_JOINTS:
        raise ValueError(f"joint paths must have shape (..., N, {N_JOINTS}), got {P.shape}")
    if not np.all(np.isfinite(P)):
        raise ValueError("joint paths contain NaN or inf")
    return P


def arm_clearance_multi(paths, env, scene: Scene, spacing: float = SPACING) -> np.ndarray:
    """paths (B, N, 7), env (B,) indices into a batched scene (None: all 0) -> clearance (B,)."""
    P = _joint_paths(paths)
    if P.ndim != 3:
        raise ValueError(f"arm_clearance_multi takes paths (B, N, {N_JOINTS}), got {P.shape}")
    if not spacing > 0:
        raise ValueError(f"spacing must be positive, got {spacing}")
    arrs = batched_scene_arrays(scene)
    env = np.zeros(len(P), np.int64) if env is None else np.ascontiguousarray(env, dtype=np.int64)
    if env.shape != P.shape[:1] or (env.size and (env.min() < 0 or env.max() >= arrs[0].shape[0])):
        raise ValueError(f"env indices {env.shape} must index the {arrs[0].shape[0]} scenes, one per path")
    clr = paths_clearance(P, env, float(spacing), *arm_arrays(), *arrs)
    m = panda()
    over = np.maximum(np.maximum(m.lower - P, P - m.upper), 0.0).max(axis=(1, 2)) if P.size else np.zeros(0)
    return np.where(over > 0, np.minimum(clr, -over), clr)


def arm_clearance(paths, scene: Scene, spacing: float = SPACING) -> np.ndarray:
    """Clearance of joint paths (..., N, 7) in one scene -> (...): negative exactly on collision."""
    P = _joint_paths(paths)
    flat = P.reshape(-1, *P.shape[-2:])
    return arm_clearance_multi(flat, None, scene, spacing).reshape(P.shape[:-2])


def configuration_clearance(q, scene: Scene, env=None) -> np.ndarray:
    """Clearance of single configurations (..., 7) -> (...); with env (B,), q (B, 7) each in its
    scene of a batched scene."""
    Q = _joint_paths(np.asarray(q, np.float64)[..., None, :])
    flat = Q.reshape(-1, 1, N_JOINTS)
    return arm_clearance_multi(flat, env, scene).reshape(Q.shape[:-2])

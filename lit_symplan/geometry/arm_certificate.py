"""A certificate that a Panda problem has no collision-free path: its two ends in different
components of a sound over-approximation of the free joint space, at a stated resolution.

The box of joint limits (or a sub-box of it) is cut into cells, ``cells[j]`` equal steps along
joint j. A cell of centre c and half widths h is **blocked** when, at c, some sphere of the cover
(``panda_spheres``) penetrates the scene, or a self pair penetrates each other, deeper than the
sphere can move within the cell:

    sdf(c_s(c)) - r_s + L_s < 0          or       |c_a(c) - c_b(c)| - r_a - r_b + L_a + L_b < 0,

    L_s = sum_j h_j min(reach[s, j], d_sj(c) + sum_{k > j} reach[s, k] h_k),

or the wrist term (link 5 against the wrist, ``wrist_table``) is below zero by more than its
Lipschitz bound on the cell,

    wrist(c6, c7) + rho6 h6 + rho7 h7 < 0,

with d_sj(c) the distance of centre s from joint j's axis at c. Along the straight joint-space
segment from c to any q of the cell, centre s moves at speed <= sum_j |q_j - c_j| times its
distance from axis j, which only the joints after j change (joint j itself turns about that
axis, the joints before it move both rigidly), by at most sum_{k > j} reach[s, k] h_k, and never
beyond reach[s, j] (``PandaSpheres.reach``). So |c_s(q) - c_s(c)| <= L_s; sdf is 1-Lipschitz, and
the wrist term changes by at most rho6 |q6 - c6| + rho7 |q7 - c7|: every configuration of a blocked
cell collides. Cells are closed; a free path passes only through
cells that are not blocked, and where it crosses from one to another it is at a free point; the
cells containing that point (none blocked) form a block of face neighbours. So a flood fill over
face neighbours that are not blocked, from one end's cell, reaches the other end's cell whenever
a free path joins them: if it stops without, the problem is **certified** infeasible at that
resolution (no continuous path with clearance >= 0 at every point, clearance being the cover's:
the expert's and the dense check's model; the meshes inside the cover are not what is proved
apart). The converse does not hold: a fill that connects the two ends proves nothing (the kept
cells over-approximate the free space), so a solvable problem is never certified and an
unsolvable one may need finer cells.

The fill is bidirectional and best-first: it grows the side with fewer cells (a pocket is used up
first), each side towards the other end, and stops at the first cell both sides reach.

A pocket may be certified at finer cells in a sub-box around its end: a free path that leaves the
box crosses one of its faces inside the joint limits, and the fill reaches the cell there. So a side
that runs out of cells without reaching such a face has its whole component in the box, and the
certificate holds for the whole joint space; a side that reaches one proves nothing.

    certify(scene, start, goal, cells, box=None, max_cells=...) -> Certificate
    blocked_cells(scene, centres, half) -> (M,) bool  (the test alone, for checks)
    motion_bounds(centres, half) -> (M, S)  the L_s of every sphere
"""
from __future__ import annotations

import heapq
from dataclasses import dataclass

import numba as nb
import numpy as np
from numba import types
from numba.typed import Dict

from .arm_collision import arm_arrays, centres_clearance, sphere_centres
from .compiled import scene_arrays
from .panda import N_JOINTS, panda
from .scene import Scene
from .wrist_table import wrist_term

_JIT = dict(cache=True, fastmath=False)
CERTIFIED, CONNECTED, UNDECIDED, ESCAPED = "certified", "connected", "undecided", "escaped"
_STATUS = (CERTIFIED, CONNECTED, UNDECIDED, ESCAPED)
ROUNDING = 1e-9     # m: a cell is blocked only below -ROUNDING, spared for the kinematics' rounding


@nb.njit(**_JIT)
def _motion_bounds(h, jf, axis, frame, reach, T, W, L):
    """L (S,) <- L_s of the module docstring for every sphere, the frames T and centres W at the cell's
    centre, half widths h (7,): no configuration of the cell has centre s farther than L_s from W[s]."""
    for s in range(frame.shape[0]):
        acc, tail = 0.0, 0.0
        for j in range(reach.shape[1] - 1, -1, -1):
            if reach[s, j] > 0.0 and h[j] > 0.0:
                f = jf[j]
                ax = T[f, 0, 0] * axis[f, 0] + T[f, 0, 1] * axis[f, 1] + T[f, 0, 2] * axis[f, 2]
                ay = T[f, 1, 0] * axis[f, 0] + T[f, 1, 1] * axis[f, 1] + T[f, 1, 2] * axis[f, 2]
                az = T[f, 2, 0] * axis[f, 0] + T[f, 2, 1] * axis[f, 1] + T[f, 2, 2] * axis[f, 2]
                dx, dy, dz = W[s, 0] - T[f, 0, 3], W[s, 1] - T[f, 1, 3], W[s, 2] - T[f, 2, 3]
                along = dx * ax + dy * ay + dz * az
                ex, ey, ez = dx - along * ax, dy - along * ay, dz - along * az
                acc += h[j] * min(reach[s, j], np.sqrt(ex * ex + ey * ey + ez * ez) + tail)
                tail += reach[s, j] * h[j]
        L[s] = acc


@nb.njit(**_JIT)
def _cell_margin(c, h, jf, parent, static, kind, qindex, axis, held, frame, centre, radius, moving, pairs,
                 wtab, wpar, reach, sc, sr, bc, bh, br, ns, nbx, T, W, L):
    """The smallest of sdf - r_s + L_s, |c_a - c_b| - r_a - r_b + L_a + L_b and the wrist term plus
    rho6 h6 + rho7 h7 at the cell (c, h): negative exactly when the cell is blocked (module
    docstring). L (S,) is scratch."""
    sphere_centres(c, parent, static, kind, qindex, axis, held, frame, centre, T, W)
    _motion_bounds(h, jf, axis, frame, reach, T, W, L)
    return min(centres_clearance(W, radius, moving, pairs, sc, sr, bc, bh, br, ns, nbx, L),
               wrist_term(c, wtab, wpar) + wpar[4] * h[5] + wpar[5] * h[6])


@nb.njit(parallel=True, **_JIT)
def _margins(C, h, jf, parent, static, kind, qindex, axis, held, frame, centre, radius, moving, pairs, wtab,
             wpar, reach, sc, sr, bc, bh, br, ns, nbx):
    """Cell centres C (M, 7), half widths h (7,) -> (M,) ``_cell_margin``."""
    out = np.empty(C.shape[0])
    for m in nb.prange(C.shape[0]):
        T = np.empty((parent.shape[0], 4, 4))
        W = np.empty((frame.shape[0], 3))
        L = np.empty(frame.shape[0])
        out[m] = _cell_margin(C[m], h, jf, parent, static, kind, qindex, axis, held, frame, centre, radius,
                              moving, pairs, wtab, wpar, reach, sc, sr, bc, bh, br, ns, nbx, T, W, L)
    return out


@nb.njit(**_JIT)
def _fill(i0, i1, n, lo, w, max_cells, open_lo, open_hi, inside, jf, parent, static, kind, qindex, axis, held,
          frame, centre, radius, moving, pairs, wtab, wpar, reach, sc, sr, bc, bh, br, ns, nbx):
    """The bidirectional best-first fill between the cells i0, i1 (7,) of the grid n (7,) of cells of
    widths w from lo -> (status 0 certified / 1 connected / 2 undecided, cells reached from each end (2,),
    cells found blocked (margin < -ROUNDING), the route (R,) of cell keys from i0's to i1's when
    connected; 3 escaped: both sides reached an open face). A side that runs out of cells without meeting
    the other and without reaching an open face (open_lo / open_hi (7,): the box's lower / upper face
    of joint j lies inside the joint limits) certifies; inside (2,): whether each end is in the box."""
    d = n.shape[0]
    stride = np.empty(d, np.int64)
    stride[d - 1] = 1
    for j in range(d - 2, -1, -1):
        stride[j] = stride[j + 1] * n[j + 1]
    h = w / 2.0
    T = np.empty((parent.shape[0], 4, 4))
    W = np.empty((frame.shape[0], 3))
    L = np.empty(frame.shape[0])
    q = np.empty(d)
    idx = np.empty(d, np.int64)
    k0, k1 = np.int64(0), np.int64(0)
    for j in range(d):
        k0 += i0[j] * stride[j]
        k1 += i1[j] * stride[j]
    count = np.zeros(2, np.int64)
    none = np.empty(0, np.int64)
    if inside[0] and inside[1] and k0 == k1:
        return 1, count + 1, 0, np.array([k0])
    label = Dict.empty(key_type=types.int64, value_type=types.int8)
    came = Dict.empty(key_type=types.int64, value_type=types.int64)     # the cell each was reached from
    heap0 = [(0.0, k0)]
    heap1 = [(0.0, k1)]
    escaped = np.zeros(2, np.bool_)
    for side, k, i in ((0, k0, i0), (1, k1, i1)):
        if inside[side]:
            label[k] = np.int8(side + 1)
            came[k] = -1
            count[side] = 1
            escaped[side] = _on_open_face(i, n, open_lo, open_hi)
        else:                                    # an end outside the box: its side is out already
            escaped[side] = True
    if not inside[0]:
        heap0.pop()
    if not inside[1]:
        heap1.pop()
    blocked = 0
    while True:
        if (len(heap0) == 0 and not escaped[0]) or (len(heap1) == 0 and not escaped[1]):
            return 0, count, blocked, none
        if escaped[0] and escaped[1]:
            return 3, count, blocked, none
        side = 1 if escaped[0] else 0 if escaped[1] else (0 if count[0] <= count[1] else 1)
        heap = heap0 if side == 0 else heap1
        tgt = i1 if side == 0 else i0
        _, key = heapq.heappop(heap)
        rest = key
        for j in range(d):
            idx[j] = rest // stride[j]
            rest -= idx[j] * stride[j]
        for j in range(d):
            for step in (-1, 1):
                v = idx[j] + step
                if v < 0 or v >= n[j]:
                    continue
                nk = key + step * stride[j]
                got = label.get(nk, np.int8(0))
                if got == 2 - side:                      # reached by the other end's side: connected
                    return 1, count, blocked, _route(came, key, nk, side)
                if got != 0:
                    continue
                if count[0] + count[1] + blocked >= max_cells:
                    return 2, count, blocked, none
                idx[j] = v
                for k in range(d):
                    q[k] = lo[k] + (idx[k] + 0.5) * w[k]
                mg = _cell_margin(q, h, jf, parent, static, kind, qindex, axis, held, frame, centre, radius,
                                  moving, pairs, wtab, wpar, reach, sc, sr, bc, bh, br, ns, nbx, T, W, L)
                if mg < -ROUNDING:
                    label[nk] = np.int8(3)
                    blocked += 1
                else:
                    label[nk] = np.int8(side + 1)
                    came[nk] = key
                    count[side] += 1
                    if _on_open_face(idx, n, open_lo, open_hi):
                        escaped[side] = True
                    dist = 0.0
                    for k in range(d):
                        dist += ((idx[k] - tgt[k]) * w[k]) ** 2
                    heapq.heappush(heap, (np.sqrt(dist), nk))
                idx[j] = v - step


@nb.njit(**_JIT)
def _on_open_face(idx, n, open_lo, open_hi):
    for j in range(n.shape[0]):
        if (idx[j] == 0 and open_lo[j]) or (idx[j] == n[j] - 1 and open_hi[j]):
            return True
    return False


@nb.njit(**_JIT)
def _route(came, key, other, side):
    """The cells from the start's root to the meeting and on to the goal's root -> (R,) keys; ``key`` is
    side ``side``'s cell, ``other`` the other side's."""
    a, b = (key, other) if side == 0 else (other, key)
    head = []
    while a >= 0:
        head.append(a)
        a = came[a]
    out = head[::-1]
    while b >= 0:
        out.append(b)
        b = came[b]
    return np.array(out)


def _joint_frames() -> np.ndarray:
    """(7,) the chain frame each arm joint turns."""
    m = panda()
    return np.array([int(np.flatnonzero(m.qindex == j)[0]) for j in range(N_JOINTS)], np.int64)


def _scene_tail(scene: Scene) -> tuple:
    arrs = scene_arrays(scene)
    return arrs + (int(arrs[1].shape[0]), int(arrs[3].shape[0]))


def blocked_cells(scene: Scene, centres, half) -> np.ndarray:
    """Cells of centres (M, 7) and half widths half (7,) -> (M,) bool: every configuration of the
    cell collides (the test of the module docstring; False says nothing)."""
    C, h = _cells(centres, half)
    return _margins(C, h, _joint_frames(), *arm_arrays(), *_scene_tail(scene)) < -ROUNDING


@nb.njit(parallel=True, **_JIT)
def _all_motion_bounds(C, h, jf, parent, static, kind, qindex, axis, held, frame, centre, reach):
    out = np.empty((C.shape[0], frame.shape[0]))
    for m in nb.prange(C.shape[0]):
        T = np.empty((parent.shape[0], 4, 4))
        W = np.empty((frame.shape[0], 3))
        sphere_centres(C[m], parent, static, kind, qindex, axis, held, frame, centre, T, W)
        _motion_bounds(h, jf, axis, frame, reach, T, W, out[m])
    return out


def motion_bounds(centres, half) -> np.ndarray:
    """Cells of centres (M, 7), half widths half (7,) -> (M, S): L_s, how far each sphere centre of the
    cover (``panda_spheres`` order) can be from where it is at the cell's centre, anywhere in the cell."""
    C, h = _cells(centres, half)
    a = arm_arrays()
    return _all_motion_bounds(C, h, _joint_frames(), *a[:8], a[-1])


def _cells(centres, half):
    C = np.ascontiguousarray(np.asarray(centres, np.float64).reshape(-1, N_JOINTS))
    h = np.ascontiguousarray(np.asarray(half, np.float64))
    if h.shape != (N_JOINTS,) or not np.all(np.isfinite(h)) or np.any(h < 0):
        raise ValueError(f"half widths must be {N_JOINTS} finite numbers >= 0, got {half!r}")
    if not np.all(np.isfinite(C)):
        raise ValueError("cell centres contain NaN or inf")
    return C, h


@dataclass(frozen=True)
class Certificate:
    """What ``certify`` found. status: ``CERTIFIED`` (no free path joins the ends), ``CONNECTED`` (the
    fill joined them: nothing is proved), ``UNDECIDED`` (max_cells ran out), ``ESCAPED`` (both sides
    reached an open face of a sub-box: nothing is proved); cells (7,)
    per joint, lower / upper (7,) the box, width (7,) the cells' widths (the resolution), reached (2,)
    the cells the fill kept from the start's and from the goal's side, blocked the cells it found
    blocked, route (R, 7) the centres of the cells from the start's to the goal's when connected
    (empty otherwise): where the over-approximation joins them, a candidate corridor, not a path."""

    status: str
    cells: tuple
    lower: np.ndarray
    upper: np.ndarray
    width: np.ndarray
    reached: tuple
    blocked: int
    route: np.ndarray

    @property
    def certified(self) -> bool:
        return self.status == CERTIFIED


def certify(scene: Scene, start, goal, cells, box=None, max_cells: int = 20_000_000,
            closed: bool = False) -> Certificate:
    """Whether start and goal (7,) lie in different components of the free joint space, at ``cells``
    (7 ints >= 1: cells per joint) of ``box`` ((lower, upper), each (7,); None: the joint limits)
    -> Certificate. In a sub-box, a side whose fill reaches a face of the box inside the joint
    limits may leave it and proves nothing; a side that runs out of cells first has its whole
    component inside the box, so its certificate holds in the whole joint space (an end may lie
    outside the box: its side is out from the start; one end must be inside). closed=True makes
    the faces walls instead: a certificate only for the paths that stay in the box. max_cells
    bounds the cells the fill may look at (memory: about 200 bytes each)."""
    from .arm_collision import configuration_clearance
    m = panda()
    lo, hi = (m.lower, m.upper) if box is None else box
    lo, hi = np.array(lo, np.float64).reshape(-1), np.array(hi, np.float64).reshape(-1)
    if lo.shape != (N_JOINTS,) or hi.shape != (N_JOINTS,) or not np.all(lo < hi):
        raise ValueError(f"box must be (lower, upper) with lower < upper, {N_JOINTS} joints each, "
                         f"got {box!r}")
    if np.any(lo < m.lower - 1e-12) or np.any(hi > m.upper + 1e-12):
        raise ValueError("box must lie inside the joint limits")
    n = np.array(cells).reshape(-1)
    if n.shape != (N_JOINTS,) or n.dtype.kind not in "iu" or np.any(n < 1):
        raise ValueError(f"cells must be {N_JOINTS} integers >= 1, got {cells!r}")
    n = n.astype(np.int64)
    if float(np.prod(n.astype(np.float64))) >= 2.0 ** 62:
        raise ValueError(f"cells {tuple(n)} are too many to index ({np.prod(n.astype(float)):.3g})")
    if isinstance(max_cells, bool) or not isinstance(max_cells, (int, np.integer)) or max_cells < 2:
        raise ValueError(f"max_cells must be an integer >= 2, got {max_cells!r}")
    ends = []
    for name, q in (("start", start), ("goal", goal)):
        q = m.check(name, q)
        if q.shape != (N_JOINTS,):
            raise ValueError(f"{name} must be one configuration ({N_JOINTS},), got {q.shape}")
        if configuration_clearance(q, scene) < 0:
            raise ValueError(f"{name} in collision: nothing to certify")
        ends.append(q)
    inside = np.array([bool(np.all(q >= lo) and np.all(q <= hi)) for q in ends])
    if not inside.any():
        raise ValueError("start and goal both lie outside the box")
    w = (hi - lo) / n
    idx = [np.clip(np.floor((q - lo) / w).astype(np.int64), 0, n - 1) for q in ends]
    centres = np.stack([lo + (i + 0.5) * w for i in idx])
    if blocked_cells(scene, centres, w / 2)[inside].any():                    # pragma: no cover
        raise RuntimeError("a free end's cell was found blocked: the bound is unsound")
    open_lo = np.zeros(N_JOINTS, np.bool_) if closed else lo > m.lower + 1e-12
    open_hi = np.zeros(N_JOINTS, np.bool_) if closed else hi < m.upper - 1e-12
    status, reached, blocked, keys = _fill(idx[0], idx[1], n, lo, w, int(max_cells), open_lo, open_hi, inside,
                                           _joint_frames(), *arm_arrays(), *_scene_tail(scene))
    idx = np.stack(np.unravel_index(keys, tuple(n)), -1).reshape(-1, N_JOINTS)
    return Certificate(_STATUS[status], tuple(int(v) for v in n), lo, hi, w, tuple(int(v) for v in reached),
                       int(blocked), lo + (idx + 0.5) * w)

"""The exact self-check of link 5 against the wrist: a (q6, q7) table of the mesh judge's distance.

Link 5's hull and the wrist's hulls (body 7: link 7, the hand, the fingers held at
``FINGER_OPENING``) nest around joint 6, so no sphere cover of the two separates them where the
meshes do not touch. But their relative pose depends on q6 and q7 alone, so the judge's signed
distance between them (``PandaMeshJudge``: pybullet's ``getClosestPoints`` on the convex hulls,
the minimum over the judged pairs of link 5 and a wrist link) is a function d(q6, q7) of two
variables, measured here once on the grid

    q6 = lo6 + i h6 (i < n6),   q7 = lo7 + k h7 (k < n7),   over the joint limits, h <= ``STEP``.

Between grid points it is bounded below by motion. In link 5's frame a turn dq6 moves every
wrist hull point at most rho6 |dq6| (rho6: the largest distance of one from joint 6's axis, over
q7), and dq7 at most rho7 |dq7| (its distance from joint 7's axis). A signed distance of two
convex bodies is the best separating-axis gap (support functions), which a motion of one body
by at most delta per point changes by at most delta, for contact depths as for gaps. So

    d(q) >= bound(q) = max_corners c of the grid cell [d(c) - rho6 |q6 - c6| - rho7 |q7 - c7|] - slack,

``slack`` covering pybullet's own accuracy (the distance at one (q6, q7) from other values of
q1..q5, measured at the build). ``bound`` is the checks' term for the pair (it is positive only
where the judge sees no contact), and it is Lipschitz: |bound(q) - bound(q')| <= rho6 |dq6| +
rho7 |dq7|, which the dense check, the continuous edge check and the certificate use as its motion
bound. Inside a cell that holds for a max of such cones; across cells it needs the table itself
Lipschitz on the grid (then a corner of the next cell never beats a shared one on the line between),
which pybullet's measurements are only up to its noise, so the build lowers each value to the
largest Lipschitz function below the measured ones (``lipschitz_floor``: the change is reported,
microns where rho6 and rho7 are right). The cost kernels use the bilinear interpolation of the
table (``interpolate``), whose gradient is piecewise constant.

The table ships with the package (``wrist_table.npz``, float32 rounded down, with the URDF's and
the meshes' sha256, the finger opening, the grid, rho6, rho7 and slack); loading refuses one
built for another robot. pybullet is needed only to build it:

    python -m lit_symplan.geometry.wrist_table --build      # ~1 CPU-minute: 233k judge queries x 4 pairs

    wrist_table()            -> WristTable (cached): table (n6, n7), params (7,), sha256 of the file
    wrist_term(q, tab, par)  -> bound(q[5], q[6]) (numba; inf for an empty table: no term)
"""
from __future__ import annotations

import argparse
import functools
import hashlib
import json
import os
import sys
from dataclasses import dataclass

import numba as nb
import numpy as np

from .panda import FINGER_OPENING, panda, urdf_path
from .panda_spheres import TABLED_BODIES as BODIES  # link 5's body and the wrist's: the pair the table checks
from .panda_spheres import frame_bodies, link_collision_files, link_collision_points

TABLE_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "wrist_table.npz")
JOINTS = (5, 6)         # q indices of joints 6 and 7
STEP = 0.01             # rad: the grid's largest step (a cell's worst loss (rho6 + rho7) STEP / 2 ~ 2 mm)
REACH = 0.5             # m: getClosestPoints' threshold, above every distance of the pair (0.16 m at most)
RHO_PAD = 0.002         # m: added to rho6, rho7 for pybullet's collision margin around the hulls
_SLACK_PROBES = 4000    # random full configurations at grid values measuring pybullet's accuracy
_SEED = 1234
_REBUILD = "python -m lit_symplan.geometry.wrist_table --build"
_JIT = dict(cache=True, fastmath=False)


@nb.njit(**_JIT)
def _cell(x, lo, h, n):
    """The grid cell [i, i + 1] (0 <= i <= n - 2) holding x, clipped to the grid's ends."""
    return int(min(max((x - lo) / h, 0.0), n - 2.0))


@nb.njit(**_JIT)
def wrist_bound(q6, q7, tab, par):
    """bound(q6, q7) of the module docstring; par = (lo6, lo7, h6, h7, rho6, rho7, slack)."""
    lo6, lo7, h6, h7, rho6, rho7 = par[0], par[1], par[2], par[3], par[4], par[5]
    i = _cell(q6, lo6, h6, tab.shape[0])
    k = _cell(q7, lo7, h7, tab.shape[1])
    best = -np.inf
    for a in range(2):
        d6 = rho6 * abs(q6 - (lo6 + (i + a) * h6))
        for b in range(2):
            v = tab[i + a, k + b] - d6 - rho7 * abs(q7 - (lo7 + (k + b) * h7))
            if v > best:
                best = v
    return best - par[6]


@nb.njit(**_JIT)
def wrist_term(q, tab, par):
    """The pair's term at configuration q (7,): ``wrist_bound`` at (q6, q7); inf when tab is empty."""
    if tab.shape[0] == 0:
        return np.inf
    return wrist_bound(q[5], q[6], tab, par)


@nb.njit(**_JIT)
def wrist_speed(a, b, par):
    """rho6 |b6 - a6| + rho7 |b7 - a7|: how fast the term can fall per unit t along a -> b."""
    return par[4] * abs(b[5] - a[5]) + par[5] * abs(b[6] - a[6])


@nb.njit(**_JIT)
def interpolate(q6, q7, tab, par):
    """The table's bilinear interpolation at (q6, q7) less slack -> (value, d/dq6, d/dq7)."""
    lo6, lo7, h6, h7 = par[0], par[1], par[2], par[3]
    i = _cell(q6, lo6, h6, tab.shape[0])
    k = _cell(q7, lo7, h7, tab.shape[1])
    u0, w0 = (q6 - lo6) / h6 - i, (q7 - lo7) / h7 - k
    u, w = min(max(u0, 0.0), 1.0), min(max(w0, 0.0), 1.0)
    a, b, c, d = tab[i, k], tab[i, k + 1], tab[i + 1, k], tab[i + 1, k + 1]
    v = (1 - u) * ((1 - w) * a + w * b) + u * ((1 - w) * c + w * d)
    # beyond the table (outside the joint limits) the value is held constant, so is its slope zero
    d6 = ((1 - w) * (c - a) + w * (d - b)) / h6 if u0 == u else 0.0
    d7 = ((1 - u) * (b - a) + u * (d - c)) / h7 if w0 == w else 0.0
    return v - par[6], d6, d7


# ---------------------------------------------------------------------------- the data file
@dataclass(frozen=True)
class WristTable:
    """table (n6, n7) float64 (the file's float32 values, exact), params (7,) = (lo6, lo7, h6, h7,
    rho6, rho7, slack), meta: the file's provenance, sha256: the file's digest (in the data's
    fingerprint)."""

    table: np.ndarray
    params: np.ndarray
    meta: dict
    sha256: str


def robot_digest() -> dict:
    """sha256 of the URDF and of the collision meshes of link 5 and the wrist, and the finger opening."""
    files = link_collision_files()
    names = [n for n in files if _body_of(n) in BODIES]
    h = hashlib.sha256()
    for n in sorted(names):
        for fn in files[n]:
            with open(fn, "rb") as f:
                h.update(f.read())
    with open(urdf_path(), "rb") as f:
        urdf = hashlib.sha256(f.read()).hexdigest()
    return {"urdf_sha256": urdf, "meshes_sha256": h.hexdigest(), "finger_opening": FINGER_OPENING}


def _body_of(name: str) -> int:
    return int(frame_bodies()[panda().frame(name)])


def grid() -> tuple:
    """(lo (2,), h (2,), n (2,)) of joints 6 and 7: their limits cut into steps of at most STEP."""
    m = panda()
    lo, hi = m.lower[list(JOINTS)], m.upper[list(JOINTS)]
    n = np.ceil((hi - lo) / STEP).astype(np.int64) + 1
    return lo, (hi - lo) / (n - 1), n


@functools.cache
def wrist_table(path: str = TABLE_FILE) -> WristTable:
    """The shipped table, checked against this robot; ValueError (one line) on any mismatch."""
    if not os.path.isfile(path):
        raise ValueError(f"no wrist table at {path}; build it: {_REBUILD}")
    with open(path, "rb") as f:
        digest = hashlib.sha256(f.read()).hexdigest()
    with np.load(path, allow_pickle=False) as d:
        tab, meta = np.asarray(d["table"]), json.loads(str(d["meta"]))
    want = robot_digest()
    for key, v in want.items():
        if meta.get(key) != v:
            raise ValueError(f"{path} was built for {key} {meta.get(key)!r}, this robot has {v!r}; "
                             f"rebuild it: {_REBUILD}")
    lo, h, n = grid()
    same = np.allclose(meta["lo"], lo, rtol=0, atol=1e-12) and np.allclose(meta["h"], h, rtol=0, atol=1e-12)
    if tab.shape != tuple(n) or tab.dtype != np.float32 or not same or not np.all(np.isfinite(tab)):
        raise ValueError(f"{path}: table {tab.shape} {tab.dtype} on grid lo {meta.get('lo')} "
                         f"h {meta.get('h')} is not this robot's {tuple(n)} lo {lo.tolist()} h {h.tolist()}; "
                         f"rebuild: {_REBUILD}")
    params = np.array([lo[0], lo[1], h[0], h[1], meta["rho6"], meta["rho7"], meta["slack"]], np.float64)
    return WristTable(np.ascontiguousarray(tab, np.float64), params, meta, digest)


# ---------------------------------------------------------------------------- building it
def lipschitz_floor(D: np.ndarray, a: float, b: float) -> np.ndarray:
    """The largest F <= D (n6, n7) with |F[i, k] - F[i', k']| <= a |i - i'| + b |k - k'|:
    F = min over cells c' of D[c'] + a |di| + b |dk|, the kernel's sum of one-dimensional terms
    making it two passes each way along each axis."""
    F = np.array(D, np.float64)
    for axis, step in ((0, a), (1, b)):
        F = np.moveaxis(F, axis, 0)
        for i in range(1, F.shape[0]):
            np.minimum(F[i], F[i - 1] + step, out=F[i])
        for i in range(F.shape[0] - 2, -1, -1):
            np.minimum(F[i], F[i + 1] + step, out=F[i])
        F = np.moveaxis(F, 0, axis)
    return F


def judge_pairs(J) -> list:
    """The (link, link) pairs of a ``PandaMeshJudge`` between link 5's body and the wrist's."""
    pairs = [(a, b) for a, b in J.self_pairs if {J.link_body[a], J.link_body[b]} == set(BODIES)]
    if not pairs:                                                          # pragma: no cover
        raise RuntimeError("the mesh judge judges no pair of link 5 and the wrist")
    return pairs


def judge_distance(J, pairs, q, reach: float = REACH) -> float:
    """The judge's signed distance at q (7,) over ``pairs``: min of getClosestPoints' distances
    (``reach`` when none is within it)."""
    J._set(q)
    p, cid, robot = J.p, J.cid, J.robot
    return min([min([c[8] for c in p.getClosestPoints(robot, robot, reach, linkIndexA=a, linkIndexB=b,
                                                       physicsClientId=cid)], default=reach)
                for a, b in pairs])


def grid_configurations(i6, i7, rest=None) -> np.ndarray:
    """Grid indices (M,), (M,) -> configurations (M, 7) at those (q6, q7); the other joints at
    ``rest`` (M, 5) or the middle of their limits (the pair does not depend on them)."""
    m = panda()
    lo, h, _ = grid()
    i6, i7 = np.asarray(i6), np.asarray(i7)
    Q = np.tile((m.lower + m.upper) / 2, (len(i6), 1))
    if rest is not None:
        Q[:, :5] = rest
    Q[:, JOINTS[0]] = lo[0] + i6 * h[0]
    Q[:, JOINTS[1]] = lo[1] + i7 * h[1]
    return Q


def wrist_rho(step7: float) -> tuple:
    """(rho6, rho7): the largest distance of a wrist hull vertex from joint 6's axis over q7 (on a
    grid of step ``step7``, plus the rho7 step7 / 2 a point moves between its values) and from
    joint 7's axis, each plus RHO_PAD. Vertices suffice: the distance from an axis is convex."""
    from scipy.spatial import ConvexHull

    m = panda()
    pts = link_collision_points()
    names = [n for n in pts if _body_of(n) == BODIES[1]]
    q7 = np.arange(m.lower[JOINTS[1]], m.upper[JOINTS[1]] + step7, step7)
    Q = np.tile((m.lower + m.upper) / 2, (len(q7), 1))
    Q[:, JOINTS[1]] = q7
    T = m.fk(Q)
    X = np.concatenate([(pts[n][ConvexHull(pts[n]).vertices] @ np.swapaxes(T[:, m.frame(n), :3, :3], 1, 2)
                         + T[:, m.frame(n), None, :3, 3]) for n in names], axis=1)      # (C, V, 3) world
    rho = []
    for j in JOINTS:
        f = int(np.flatnonzero(m.qindex == j)[0])
        o = T[:, f, :3, 3][:, None]
        a = np.einsum("cij,j->ci", T[:, f, :3, :3], m.axis[f])[:, None]
        d = X - o
        rho.append(float(np.linalg.norm(d - np.sum(d * a, -1, keepdims=True) * a, axis=-1).max()))
    rho6, rho7 = rho[0] + rho[1] * step7 / 2, rho[1]
    return rho6 + RHO_PAD, rho7 + RHO_PAD


def build(path: str = TABLE_FILE, progress: bool = True) -> dict:
    """Measure the table with the mesh judge and write it to ``path`` -> its meta."""
    import pybullet

    from .mesh_judge import PandaMeshJudge
    from .scene import Scene
    lo, h, n = grid()
    empty = Scene(np.full((1, 3), 50.0), np.array([0.1]), np.zeros((0, 3)), np.zeros((0, 3)),
                  np.zeros((0, 3, 3)))            # no clutter: only the robot
    D = np.empty(tuple(n))
    with PandaMeshJudge(empty) as J:
        pairs = judge_pairs(J)
        for i in range(n[0]):
            Q = grid_configurations(np.full(n[1], i), np.arange(n[1]))
            D[i] = [judge_distance(J, pairs, q) for q in Q]
            if progress and i % 50 == 0:
                print(f"q6 row {i}/{n[0]}", file=sys.stderr, flush=True)
        # pybullet's accuracy: the same (q6, q7) with the other joints anywhere
        rng = np.random.default_rng(_SEED)
        m = panda()
        i6, i7 = rng.integers(0, n[0], _SLACK_PROBES), rng.integers(0, n[1], _SLACK_PROBES)
        rest = rng.uniform(m.lower[:5], m.upper[:5], size=(_SLACK_PROBES, 5))
        probe = np.array([judge_distance(J, pairs, q) for q in grid_configurations(i6, i7, rest)])
        names = [(J.link_name[a], J.link_name[b]) for a, b in pairs]
    err = float(np.abs(probe - D[i6, i7]).max())
    rho6, rho7 = wrist_rho(float(h[1]))
    # Lipschitz on the grid with the runtime's constants, a 1e-4 share spared for the float32 rounding
    F = lipschitz_floor(D, (1 - 1e-4) * rho6 * h[0], (1 - 1e-4) * rho7 * h[1])
    tab = F.astype(np.float32)
    tab = np.where(tab.astype(np.float64) > F, np.nextafter(tab, np.float32(-np.inf)), tab)   # rounded down
    meta = {**robot_digest(), "lo": lo.tolist(), "h": h.tolist(), "n": n.tolist(), "rho6": rho6, "rho7": rho7,
            "slack": 2 * err + 1e-6, "probe_error": err,
            "lipschitz_lowered_max": float(np.max(D - F)), "reach": REACH, "pairs": names,
            "pybullet": pybullet.getAPIVersion(), "built_by": _REBUILD}
    np.savez_compressed(path, table=tab, meta=np.array(json.dumps(meta, sort_keys=True)))
    return meta


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", action="store_true", help="measure the table with the mesh judge and write it")
    ap.add_argument("--out", default=TABLE_FILE, help="where to write it (default: the package's file)")
    a = ap.parse_args(argv)
    if not a.build:
        ap.error("nothing to do: pass --build")
    meta = build(a.out)
    print(json.dumps({k: v for k, v in meta.items() if k != "pairs"}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Spheres covering the Panda's collision meshes, fitted here from the URDF's own .obj files.

For every link with a collision mesh (read through pytorch_kinematics' URDF parser: file,
origin, scale), the mesh's vertices are put in the link frame and replaced by their convex
hull, which is the shape pybullet collides a URDF .obj mesh as. The hull is covered by K
spheres (``SPHERES_PER_LINK``):

    1. points: the hull's vertices, ``_SAMPLES`` points uniform on its faces (area-weighted)
       and ``_SAMPLES`` uniform inside it (in the tetrahedra of centroid and face), seeded, and
       ``_SAMPLES`` more on its faces, with their faces' outward normals;
    2. centres: Lloyd's k-means on those points, started from a farthest-point choice, then
       moved (``_refine``, Adam steps) to reduce the cover's excess: the mean over the face
       points of how far the union of spheres reaches beyond the hull along the outward normal.
       k-means cells are compact blobs, and a sphere around a blob of a thick link sticks out
       35-55 mm past the hull's faces; the refined spheres sit deeper, larger and flatter to the
       faces (the mean excess halves, 30 -> 13 mm on link 1);
    3. radii: each point goes to the sphere it lies deepest in (``_cells``: from the nearest
       centre's cells, points move to spheres that already contain them, so no radius grows
       and far cells shrink), each radius the farthest point of its cell, so every point is
       covered; then all radii of the link grow by the largest shortfall measured on a second,
       independent and four times denser point set, plus ``SLACK``.

So the union of a link's spheres contains its hull up to the density of that check, and any
obstacle the spheres clear, the mesh clears: the mesh judge (``geometry/mesh_judge.py``)
measures it. The fixed base is covered instead by spheres centred on the base's z axis that
contain its hull turned through every angle (``fit_axial_spheres``): the base is then
symmetric under the turns about that axis that act on the arm, so self-collision with it (the
only use of its spheres) is exactly invariant, as the base-yaw frame needs.

Bodies for self-collision: a frame belongs to the rigid body of the last arm joint above it (0:
the fixed base, 1..7: the links moved by joint 1..7; the hand and the held fingers join body 7);
sphere pairs of bodies two or more apart are checked, except link 5 against the wrist (body 7:
link 7, the hand, the fingers; ``TABLED_BODIES``): their hulls nest around joint 6 (18 mm
apart at most configurations), so any two covers of them overlap everywhere. That pair is checked
instead by the mesh judge's own distance, tabulated over (q6, q7) (``geometry/wrist_table.py``).

    panda_spheres()  -> PandaSpheres: frame (S,), local centres (S, 3), radius (S,), body (S,),
                        moving (S,) bool, self_pairs (P, 2), reach (S, 7)
"""
from __future__ import annotations

import contextlib
import functools
import io
import os
from dataclasses import dataclass

import numba as nb
import numpy as np

from .panda import N_JOINTS, panda, urdf_path

SPHERES_PER_LINK = {"panda_link0": 3, "panda_link1": 4, "panda_link2": 4, "panda_link3": 4,
                    "panda_link4": 4, "panda_link5": 6, "panda_link6": 4, "panda_link7": 3,
                    "panda_hand": 4, "panda_leftfinger": 2, "panda_rightfinger": 2}
SLACK = 5e-4          # m added to every radius beyond the measured shortfall
TABLED_BODIES = (5, 7)  # link 5's body and the wrist's: checked by geometry/wrist_table.py, not by spheres
_SAMPLES = 3000
_REFINE_ITERS = 100
_REFINE_LR = 3e-3   # m: Adam's first step on the centres
_THIN = 3            # the centres are refined on every _THIN-th sample (the radii use all)
_SEED = 1234


def read_obj_vertices(path: str) -> np.ndarray:
    """The ``v x y z`` lines of a Wavefront .obj -> (V, 3) float64."""
    out = []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                out.append([float(t) for t in line.split()[1:4]])
    if not out:
        raise ValueError(f"{path} has no vertices")
    return np.array(out, np.float64)


def _rpy_matrix(rpy) -> np.ndarray:
    """URDF fixed-axis roll-pitch-yaw -> R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _collisions() -> list:
    """[(link name, mesh file, scale (3,) or 1, origin (rpy, xyz) or None)] for every collision
    element of the URDF (read through pytorch_kinematics' parser)."""
    from pytorch_kinematics.urdf_parser_py.urdf import URDF
    path = urdf_path()
    with open(path, "rb") as f:
        with contextlib.redirect_stderr(io.StringIO()):     # skipped tags (material, contact)
            robot = URDF.from_xml_string(f.read())
    root = os.path.dirname(path)
    return [(link.name, os.path.join(root, c.geometry.filename.replace("package://", "")),
             np.asarray(c.geometry.scale if c.geometry.scale else 1.0),
             None if c.origin is None else (c.origin.rpy, c.origin.xyz))
            for link in robot.links for c in link.collisions]


def link_collision_files() -> dict:
    """{link name: [its collision mesh files]} for every link with one."""
    out = {}
    for name, fn, _, _ in _collisions():
        out.setdefault(name, []).append(fn)
    return out


def link_collision_points() -> dict:
    """{link name: (V, 3) collision-mesh vertices in the link frame} for every link with one."""
    out = {}
    for name, fn, scale, origin in _collisions():
        V = read_obj_vertices(fn) * scale
        if origin is not None:
            V = V @ _rpy_matrix(origin[0]).T + np.asarray(origin[1])
        out[name] = np.concatenate([out[name], V]) if name in out else V
    return out


def _face_samples(V: np.ndarray, n: int, rng: np.random.Generator):
    """n points uniform on the faces of the convex hull of V (area-weighted) -> points (n, 3),
    their faces' outward unit normals (n, 3), and the hull."""
    from scipy.spatial import ConvexHull
    hull = ConvexHull(V)
    tri = V[hull.simplices]                                          # (T, 3, 3)
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    k = rng.choice(len(tri), size=n, p=area / area.sum())
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    surf = tri[k, 0] + u[:, None] * (tri[k, 1] - tri[k, 0]) + v[:, None] * (tri[k, 2] - tri[k, 0])
    return surf, hull.equations[k, :3], hull


def _hull_samples(V: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """Hull vertices + n points on the hull's faces + n points inside it -> (M, 3)."""
    surf, _, hull = _face_samples(V, n, rng)
    tri = V[hull.simplices]
    # inside: the hull is the union of the tetrahedra (centroid, face); pick one by volume and a
    # uniform point in it (sorted uniforms give uniform barycentric weights)
    o = V[hull.vertices].mean(0)
    vol = np.abs(np.einsum("ti,ti->t", tri[:, 0] - o, np.cross(tri[:, 1] - o, tri[:, 2] - o)))
    k = rng.choice(len(tri), size=n, p=vol / vol.sum())
    w = np.diff(np.sort(rng.random((n, 3)), axis=1), axis=1, prepend=0.0, append=1.0)   # (n, 4)
    inside = w[:, :1] * o + np.einsum("nk,nkd->nd", w[:, 1:], tri[k])
    return np.concatenate([V[hull.vertices], surf, inside])


def fit_spheres(V: np.ndarray, k: int, seed: int = _SEED, iters: int = _REFINE_ITERS):
    """Cover the convex hull of V (N, 3) with k spheres -> centres (k, 3), radii (k,)."""
    if k < 1:
        raise ValueError(f"need at least one sphere, got k={k}")
    rng = np.random.default_rng(seed)
    P = _hull_samples(V, _SAMPLES, rng)
    Y, N, _ = _face_samples(V, _SAMPLES, rng)          # where the excess is measured; covered too
    P = np.concatenate([P, Y])
    C = _refine(P[::_THIN], Y[::_THIN], N[::_THIN], _kmeans(P, k), iters)
    return C, _covering_radii(P, C, _hull_samples(V, 4 * _SAMPLES, np.random.default_rng(seed + 1)))


def _kmeans(P: np.ndarray, k: int, iters: int = 50) -> np.ndarray:
    """Lloyd's k-means on the points P (M, 3) from a farthest-point start -> centres (k, 3)."""
    C = [P[np.argmax(np.linalg.norm(P - P.mean(0), axis=1))]]
    for _ in range(1, k):
        d = np.min(np.linalg.norm(P[:, None] - np.array(C)[None], axis=2), axis=1)
        C.append(P[np.argmax(d)])
    C = np.array(C)
    for _ in range(iters):
        lab = np.argmin(np.linalg.norm(P[:, None] - C[None], axis=2), axis=1)
        C = np.array([P[lab == j].mean(0) if np.any(lab == j) else C[j] for j in range(k)])
    return C


def _cells(d: np.ndarray, rounds: int = 20):
    """Distances d (M, k) of points to centres -> (cell (M,), radius (k,)) with every point within
    its cell's radius. From the nearest-centre cells, each point moves to the sphere it is deepest
    in (argmin d - r): it stays covered, so no radius grows, and radii shrink as far cells let go."""
    M, k = d.shape
    lab = np.argmin(d, axis=1)
    r = np.zeros(k)
    np.maximum.at(r, lab, d[np.arange(M), lab])
    for _ in range(rounds):
        new = np.argmin(d - r[None], axis=1)
        r_new = np.zeros(k)
        np.maximum.at(r_new, new, d[np.arange(M), new])
        if np.array_equal(new, lab):
            break
        lab, r = new, r_new
    return lab, r


def _excess(Y: np.ndarray, N: np.ndarray, C: np.ndarray, r: np.ndarray):
    """How far the union of spheres (C, r) reaches beyond hull points Y (M, 3) along their outward
    normals N -> (excess (M,), sphere reaching farthest (M,), its t = w.n + sqrt(r^2 - |w|^2 +
    (w.n)^2) parts w (M, 3), b = w.n (M,), s (M,)), w = C[sphere] - Y. Every Y must be covered."""
    W = C[None] - Y[:, None]                                        # (M, k, 3)
    B = np.einsum("mkd,md->mk", W, N)
    disc = r[None] ** 2 - np.einsum("mkd,mkd->mk", W, W) + B ** 2
    t = np.where(disc >= 0, B + np.sqrt(np.maximum(disc, 0.0)), -np.inf)
    j = np.argmax(t, axis=1)
    m = np.arange(len(Y))
    return t[m, j], j, W[m, j], B[m, j], np.sqrt(np.maximum(disc[m, j], 0.0))


def _refine(P: np.ndarray, Y: np.ndarray, N: np.ndarray, C: np.ndarray, iters: int) -> np.ndarray:
    """Move centres C (k, 3) so that the spheres covering P (radii from ``_cells``) reach as
    little beyond the hull as they can: the mean over surface points Y of their reach along the
    outward normal N (``_excess``), by Adam steps on that mean (its gradient through the centres
    and through each radius's farthest point). Every iterate covers P, and the best is returned."""
    k = len(C)
    m1, m2 = np.zeros_like(C), np.zeros_like(C)
    best, best_C = np.inf, C.copy()
    for it in range(1, iters + 1):
        d = np.linalg.norm(P[:, None] - C[None], axis=2)
        lab, r = _cells(d)
        e, j, w, b, sq = _excess(Y, N, C, r)
        if e.mean() < best:
            best, best_C = e.mean(), C.copy()
        sq = np.maximum(sq, 1e-3)                 # a line just grazing a sphere: bounded pull
        g = np.zeros_like(C)                       # d mean(e) / dC, through t's centre ...
        gc = N + (b[:, None] * N - w) / sq[:, None]
        for a in range(3):
            g[:, a] = np.bincount(j, gc[:, a], minlength=k)
        # ... and through r_j = |C_j - p_far(j)|
        dr = np.bincount(j, r[j] / sq, minlength=k)
        far = np.array([np.flatnonzero(lab == i)[np.argmax(d[lab == i, i])] if np.any(lab == i) else -1
                        for i in range(k)])
        u = np.where(far[:, None] >= 0, C - P[far], 0.0)
        g += dr[:, None] * u / np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-12)
        g /= len(Y)
        m1 = 0.9 * m1 + 0.1 * g
        m2 = 0.999 * m2 + 0.001 * g ** 2
        step = _REFINE_LR * (1 - (it - 1) / iters)      # linear decay to 0
        C = C - step * (m1 / (1 - 0.9 ** it)) / (np.sqrt(m2 / (1 - 0.999 ** it)) + 1e-12)
    return best_C


def shortfall(points: np.ndarray, C: np.ndarray, r: np.ndarray) -> float:
    """The largest distance by which one of points (M, 3) lies outside every sphere (C, r)
    (negative: all inside, by at least that much)."""
    return float(np.max(np.min(np.linalg.norm(points[:, None] - C[None], axis=2) - r[None], axis=1)))


def _covering_radii(P: np.ndarray, C: np.ndarray, check: np.ndarray) -> np.ndarray:
    """Radii for centres C (k, 3) that cover the samples P (``_cells``), then all grown by the
    worst shortfall on ``check`` (an independent, denser sample of the same region), plus SLACK."""
    _, r = _cells(np.linalg.norm(P[:, None] - C[None], axis=2))
    return r + max(shortfall(check, C, r), 0.0) + SLACK


def fit_axial_spheres(V: np.ndarray, k: int, seed: int = _SEED):
    """Cover the hull of V (N, 3) turned through every angle about the z axis with k spheres
    centred on that axis -> centres (k, 3), radii (k,). A point's distance to a centre on the
    axis does not change as it turns, so covering the points covers all their turns."""
    if k < 1:
        raise ValueError(f"need at least one sphere, got k={k}")
    P = _hull_samples(V, _SAMPLES, np.random.default_rng(seed))
    z0, z1 = P[:, 2].min(), P[:, 2].max()
    C = np.zeros((k, 3))
    C[:, 2] = z0 + (np.arange(k) + 0.5) * (z1 - z0) / k
    return C, _covering_radii(P, C, _hull_samples(V, 4 * _SAMPLES, np.random.default_rng(seed + 1)))


@dataclass(frozen=True)
class PandaSpheres:
    """The cover. S spheres: frame (S,) chain frame index, centre (S, 3) in that frame, radius (S,),
    body (S,) rigid body 0..7, moving (S,) False for the fixed base (never checked against the
    scene: its contacts are the scene's, not a motion's), self_pairs (P, 2) sphere indices checked
    for self-collision, reach (S, 7): reach[s, j] bounds the distance from joint j's
    axis to centre s over all configurations (0 where joint j does not move s), so centre s
    moves at most sum_j reach[s, j] |dq_j| along a joint-space segment dq."""

    frame: np.ndarray
    centre: np.ndarray
    radius: np.ndarray
    body: np.ndarray
    moving: np.ndarray
    self_pairs: np.ndarray
    reach: np.ndarray
    link_names: tuple

    @property
    def n(self) -> int:
        return len(self.radius)


def frame_bodies() -> np.ndarray:
    """(F,) rigid body of every chain frame: the index 1..7 of the last arm joint above it, 0 for none."""
    m = panda()
    body = np.zeros(m.n_frames, np.int64)
    for f in range(m.n_frames):
        p = m.parent[f]
        body[f] = m.qindex[f] + 1 if m.qindex[f] >= 0 else (body[p] if p >= 0 else 0)
    return body


def _reach(frame: int, centre: np.ndarray) -> np.ndarray:
    """(7,) bound on the distance from each arm joint's axis to a point fixed in ``frame``."""
    m = panda()
    out = np.zeros(N_JOINTS)
    chain = [frame]
    while m.parent[chain[-1]] >= 0:
        chain.append(int(m.parent[chain[-1]]))
    # walk from the point up towards the root, adding the length of every fixed offset passed
    length = float(np.linalg.norm(centre))
    for f in chain:
        if m.qindex[f] >= 0:
            out[m.qindex[f]] = length       # joint f turns about an axis through frame f's origin
        length += float(np.linalg.norm(m.static[f, :3, 3])) + abs(float(m.held[f]))
    return out



@nb.njit(cache=True, fastmath=False)
def segment_speed(a, b, reach):
    """D = max_s sum_j reach[s, j] |b_j - a_j|: the fastest a sphere centre moves per unit t."""
    D = 0.0
    for s in range(reach.shape[0]):
        v = 0.0
        for j in range(reach.shape[1]):
            v += reach[s, j] * abs(b[j] - a[j])
        if v > D:
            D = v
    return D

@functools.cache
def panda_spheres() -> PandaSpheres:
    """The fitted cover of the Panda (deterministic; cached per process)."""
    m = panda()
    pts = link_collision_points()
    unknown = set(pts) - set(SPHERES_PER_LINK)
    if unknown:                                                        # pragma: no cover
        raise ValueError(f"links with collision meshes but no sphere count: {sorted(unknown)}")
    bodies = frame_bodies()
    frame, centre, radius = [], [], []
    for name, k in SPHERES_PER_LINK.items():
        f = m.frame(name)
        C, r = fit_axial_spheres(pts[name], k) if bodies[f] == 0 else fit_spheres(pts[name], k)
        frame += [f] * k
        centre.append(C)
        radius.append(r)
    frame = np.array(frame, np.int64)
    centre, radius = np.concatenate(centre), np.concatenate(radius)
    body = bodies[frame]
    tabled = tuple(sorted(TABLED_BODIES))

    def checked(a, b):
        pair = tuple(sorted((int(body[a]), int(body[b]))))
        return pair[1] - pair[0] >= 2 and pair != tabled
    pairs = [(a, b) for a in range(len(frame)) for b in range(a + 1, len(frame)) if checked(a, b)]
    reach = np.stack([_reach(int(f), c) for f, c in zip(frame, centre)])
    return PandaSpheres(frame, np.ascontiguousarray(centre), radius, body, body > 0,
                        np.array(pairs, np.int64).reshape(-1, 2), reach, tuple(SPHERES_PER_LINK))

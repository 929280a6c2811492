"""Spheres covering the Panda's collision meshes, fitted here from the URDF's own .obj files.

For every link with a collision mesh (read through pytorch_kinematics' URDF parser: file,
origin, scale), the mesh's vertices are put in the link frame and replaced by their convex
hull, which is the shape pybullet collides a URDF .obj mesh as. The hull is covered by K
spheres (``SPHERES_PER_LINK``):

    1. points: the hull's vertices, ``_SAMPLES`` points uniform on its faces (area-weighted)
       and ``_SAMPLES`` uniform inside it (in the tetrahedra of centroid and face), seeded;
    2. centres: Lloyd's k-means on those points, started from a farthest-point choice;
    3. radii: each sphere's radius is the largest distance to the points of its cell, so every
       point is covered; then all radii of the link grow by the largest shortfall measured on
       a second, independent and four times denser point set, plus ``SLACK``.

So the union of a link's spheres contains its hull up to the density of that check, and any
obstacle the spheres clear, the mesh clears: the mesh judge (``geometry/mesh_judge.py``)
measures it. The fixed base is covered instead by spheres centred on the base's z axis that
contain its hull turned through every angle (``fit_axial_spheres``): the base is then
symmetric under the turns about that axis that act on the arm, so self-collision with it (the
only use of its spheres) is exactly invariant, as the base-yaw frame needs.

Bodies for self-collision: a frame belongs to the rigid body of the last arm joint above it (0:
the fixed base, 1..7: the links moved by joint 1..7; the hand and the held fingers join body 7);
sphere pairs of bodies two or more apart are checked. Link 5 and the wrist (body 7: link 7, the
hand, the fingers) need more: their hulls nest around joint 6 (18 mm apart at most
configurations), so the two covers overlap at every configuration. For that pair
(``SUBCOVER_PAIRS``) link 5 gets a second, pair-only cover fitted to ``wrist_reach_points``: the
samples of its hull that some wrist configuration brings within ``tau`` of a wrist hull, on a
grid of (q6, q7) (the pair's relative pose depends on nothing else), tau half the largest move
of a wrist hull point between grid neighbours; so every point of link 5's hull that the wrist
can touch is among them. They are covered as above (k-means, cell radii, grown by the shortfall
on a denser sample), and the pair checks those spheres against the wrist's: a contact of the
two hulls has a point inside both covers. The pair-only spheres are checked against nothing
else (link 5's full cover meets the scene and the other bodies).

    panda_spheres()  -> PandaSpheres: frame (S,), local centres (S, 3), radius (S,), body (S,),
                        moving (S,) bool, pair_only (S,) bool, self_pairs (P, 2), reach (S, 7)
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
SUBCOVER_PAIRS = {(5, 7): ("panda_link5", 8)}   # body pair -> (link given a pair-only cover, spheres)
_REACH_STEP = (0.04, 0.1)      # rad: the (q6, q7) grid on which the wrist's reach is found
_SAMPLES = 3000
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


def link_collision_points() -> dict:
    """{link name: (V, 3) collision-mesh vertices in the link frame} for every link with one."""
    from pytorch_kinematics.urdf_parser_py.urdf import URDF
    path = urdf_path()
    with open(path, "rb") as f:
        with contextlib.redirect_stderr(io.StringIO()):     # skipped tags (material, contact)
            robot = URDF.from_xml_string(f.read())
    root = os.path.dirname(path)
    out = {}
    for link in robot.links:
        pts = []
        for c in link.collisions:
            g = c.geometry
            fn = g.filename.replace("package://", "")
            V = read_obj_vertices(os.path.join(root, fn)) * np.asarray(g.scale if g.scale else 1.0)
            if c.origin is not None:
                V = V @ _rpy_matrix(c.origin.rpy).T + np.asarray(c.origin.xyz)
            pts.append(V)
        if pts:
            out[link.name] = np.concatenate(pts)
    return out


def _hull_samples(V: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """Hull vertices + n points on the hull's faces + n points inside it -> (M, 3)."""
    from scipy.spatial import ConvexHull
    hull = ConvexHull(V)
    tri = V[hull.simplices]                                          # (T, 3, 3)
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    k = rng.choice(len(tri), size=n, p=area / area.sum())
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    surf = tri[k, 0] + u[:, None] * (tri[k, 1] - tri[k, 0]) + v[:, None] * (tri[k, 2] - tri[k, 0])
    # inside: the hull is the union of the tetrahedra (centroid, face); pick one by volume and a
    # uniform point in it (sorted uniforms give uniform barycentric weights)
    o = V[hull.vertices].mean(0)
    vol = np.abs(np.einsum("ti,ti->t", tri[:, 0] - o, np.cross(tri[:, 1] - o, tri[:, 2] - o)))
    k = rng.choice(len(tri), size=n, p=vol / vol.sum())
    w = np.diff(np.sort(rng.random((n, 3)), axis=1), axis=1, prepend=0.0, append=1.0)   # (n, 4)
    inside = w[:, :1] * o + np.einsum("nk,nkd->nd", w[:, 1:], tri[k])
    return np.concatenate([V[hull.vertices], surf, inside])


def fit_spheres(V: np.ndarray, k: int, seed: int = _SEED, iters: int = 50):
    """Cover the convex hull of V (N, 3) with k spheres -> centres (k, 3), radii (k,)."""
    if k < 1:
        raise ValueError(f"need at least one sphere, got k={k}")
    P = _hull_samples(V, _SAMPLES, np.random.default_rng(seed))
    C = _kmeans(P, k, iters)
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


def shortfall(points: np.ndarray, C: np.ndarray, r: np.ndarray) -> float:
    """The largest distance by which one of points (M, 3) lies outside every sphere (C, r)
    (negative: all inside, by at least that much)."""
    return float(np.max(np.min(np.linalg.norm(points[:, None] - C[None], axis=2) - r[None], axis=1)))


def _covering_radii(P: np.ndarray, C: np.ndarray, check: np.ndarray) -> np.ndarray:
    """Radii for centres C (k, 3) that cover the samples P (each sample's nearest centre reaches
    it), then all grown by the worst shortfall on ``check`` (an independent, denser sample of the
    same region), plus SLACK."""
    d = np.linalg.norm(P[:, None] - C[None], axis=2)
    lab = np.argmin(d, axis=1)
    r = np.array([d[lab == j, j].max() if np.any(lab == j) else 0.0 for j in range(len(C))])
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


@nb.njit(cache=True)
def _reached(P, planes, T, tau, out):
    """out[i] |= point P[i] (link frame) satisfies n . x + d <= tau for every face of some hull h
    (planes (H, F, 4), padded with 0 x - 1) at some configuration c, x = T[c, h] applied to P[i]."""
    for i in range(P.shape[0]):
        for c in range(T.shape[0]):
            if out[i]:
                break
            for h in range(T.shape[1]):
                M = T[c, h]
                x = M[0, 0] * P[i, 0] + M[0, 1] * P[i, 1] + M[0, 2] * P[i, 2] + M[0, 3]
                y = M[1, 0] * P[i, 0] + M[1, 1] * P[i, 1] + M[1, 2] * P[i, 2] + M[1, 3]
                z = M[2, 0] * P[i, 0] + M[2, 1] * P[i, 1] + M[2, 2] * P[i, 2] + M[2, 3]
                inside = True
                for f in range(planes.shape[1]):
                    pl = planes[h, f]
                    if pl[0] * x + pl[1] * y + pl[2] * z + pl[3] > tau:
                        inside = False
                        break
                if inside:
                    out[i] = True
                    break


def _axis_distance(T: np.ndarray, f: int, X: np.ndarray) -> np.ndarray:
    """Distances (C, N) of world points X (C, N, 3) from frame f's joint axis; T (C, F, 4, 4) the frames."""
    o = T[:, f, :3, 3][:, None]
    a = np.einsum("cij,j->ci", T[:, f, :3, :3], panda().axis[f])[:, None]
    d = X - o
    return np.linalg.norm(d - np.sum(d * a, -1, keepdims=True) * a, axis=-1)


def wrist_reach_points(link: str, near_body: int, point_sets: list, pts: dict) -> tuple:
    """Of each array of ``point_sets`` ((N, 3) in ``link``'s frame, inside its hull), the points
    that a hull of body ``near_body`` comes within tau of at some configuration -> ([(M, 3)], tau).

    Only the joints between the two bodies move one relative to the other; they run over a grid
    of their limits with steps ``_REACH_STEP``, so every configuration is within half a step of a
    grid point in each of them, and a hull point moves at most its distance from that joint's axis
    times the half step (rho_j: the largest over the grid, plus what the other joints' half steps
    can add to it); tau = sum_j rho_j step_j / 2. A point is taken when it lies within tau of
    every face plane of the hull (a superset of the points within tau of the hull)."""
    from scipy.spatial import ConvexHull
    m, bodies = panda(), frame_bodies()
    f0 = m.frame(link)
    b0 = int(bodies[f0])
    joints = list(range(b0, near_body))                 # q indices of the joints between (bodies b0+1..)
    if len(joints) != len(_REACH_STEP):
        raise ValueError(f"{link} and body {near_body} are {len(joints)} joints apart, "
                         f"the grid has steps for {len(_REACH_STEP)}")
    names = [n for n in pts if bodies[m.frame(n)] == near_body]
    grids = [np.linspace(m.lower[j], m.upper[j], int(np.ceil((m.upper[j] - m.lower[j]) / st)) + 1)
             for j, st in zip(joints, _REACH_STEP)]
    steps = [g[1] - g[0] for g in grids]
    Q = np.zeros((int(np.prod([len(g) for g in grids])), N_JOINTS))
    Q[:, joints] = np.stack(np.meshgrid(*grids, indexing="ij"), -1).reshape(-1, len(joints))
    T = m.fk(Q)
    hulls = [ConvexHull(pts[n]) for n in names]
    V = [pts[n][h.vertices] for n, h in zip(names, hulls)]
    X = np.concatenate([v @ np.swapaxes(T[:, m.frame(n), :3, :3], 1, 2) + T[:, m.frame(n), None, :3, 3]
                        for n, v in zip(names, V)], axis=1)                  # (C, V, 3) world
    jf = [int(np.flatnonzero(m.qindex == j)[0]) for j in joints]
    rho = np.array([_axis_distance(T, f, X).max() for f in jf])
    move = rho * np.array(steps) / 2                     # a half step of one joint, at the grid's rho
    rho = rho + (move.sum() - move)                      # what the other joints' half steps can add
    tau = float(np.sum(rho * np.array(steps) / 2))
    F = max(len(h.equations) for h in hulls)
    planes = np.zeros((len(hulls), F, 4))
    planes[:, :, 3] = -1.0
    for i, h in enumerate(hulls):
        planes[i, :len(h.equations)] = h.equations
    Tl = np.stack([np.linalg.inv(T[:, m.frame(n)]) @ T[:, f0] for n in names], 1)   # link -> hull frames
    Tl = np.ascontiguousarray(Tl)
    out = []
    for points in point_sets:
        mask = np.zeros(len(points), np.bool_)
        _reached(np.ascontiguousarray(points, np.float64), planes, Tl, tau, mask)
        out.append(points[mask])
    return out, tau


def fit_subcover(link: str, near_body: int, k: int, pts: dict, seed: int = _SEED):
    """k spheres covering the part of ``link``'s hull that body ``near_body`` can reach -> (k, 3), (k,)."""
    V = pts[link]
    (P, check), _ = wrist_reach_points(link, near_body, [
        _hull_samples(V, _SAMPLES, np.random.default_rng(seed)),
        _hull_samples(V, 2 * _SAMPLES, np.random.default_rng(seed + 1))], pts)
    if len(P) < k:
        raise ValueError(f"body {near_body} reaches {len(P)} sample points of {link}, "
                         f"too few for {k} spheres")
    C = _kmeans(P, k)
    return C, _covering_radii(P, C, check)


@dataclass(frozen=True)
class PandaSpheres:
    """The cover. S spheres: frame (S,) chain frame index, centre (S, 3) in that frame, radius (S,),
    body (S,) rigid body 0..7, moving (S,) False for the fixed base (never checked against the
    scene: its contacts are the scene's, not a motion's) and for the pair-only spheres,
    pair_only (S,) True for a sub-cover checked against one body only (``SUBCOVER_PAIRS``; after
    the cover proper, which is the first ``(~pair_only).sum()`` spheres), self_pairs (P, 2) sphere
    indices checked for self-collision, reach (S, 7): reach[s, j] bounds the distance from joint j's
    axis to centre s over all configurations (0 where joint j does not move s), so centre s
    moves at most sum_j reach[s, j] |dq_j| along a joint-space segment dq."""

    frame: np.ndarray
    centre: np.ndarray
    radius: np.ndarray
    body: np.ndarray
    moving: np.ndarray
    pair_only: np.ndarray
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
    n_cover = len(frame)
    for (_, near), (link, k) in SUBCOVER_PAIRS.items():
        C, r = fit_subcover(link, near, k, pts)
        frame += [m.frame(link)] * k
        centre.append(C)
        radius.append(r)
    frame = np.array(frame, np.int64)
    centre, radius = np.concatenate(centre), np.concatenate(radius)
    body = bodies[frame]
    pair_only = np.arange(len(frame)) >= n_cover
    sub = {tuple(sorted(p)) for p in SUBCOVER_PAIRS}

    def checked(a, b):
        pair = tuple(sorted((int(body[a]), int(body[b]))))
        if pair in sub:      # exactly one of the two is the sub-cover, the other the near body's cover
            return bool(pair_only[a]) != bool(pair_only[b])
        return abs(pair[0] - pair[1]) >= 2 and not (pair_only[a] or pair_only[b])
    pairs = [(a, b) for a in range(len(frame)) for b in range(a + 1, len(frame)) if checked(a, b)]
    reach = np.stack([_reach(int(f), c) for f, c in zip(frame, centre)])
    return PandaSpheres(frame, np.ascontiguousarray(centre), radius, body, (body > 0) & ~pair_only, pair_only,
                        np.array(pairs, np.int64).reshape(-1, 2), reach, tuple(SPHERES_PER_LINK))

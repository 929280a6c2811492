"""The outside judge of the arm's collision check: pybullet on the URDF's collision meshes.

pybullet (DIRECT mode, no GUI) loads ``panda.urdf`` with a fixed base (its .obj collision
meshes become convex hulls), holds the fingers at ``FINGER_OPENING`` and adds every scene
sphere and box as a static body. A configuration collides for the judge when
``p.getClosestPoints`` with distance 0 reports a contact of negative distance between a moving
link and an obstacle, or between two links of the robot (``self_contact``). Every pair of links
with collision meshes is judged except a URDF parent and its child (they touch at their joint
by design) and two links of one rigid body (link 7 and the hand, joined by the massless link 8:
their contact is the same at every configuration). That is more than our cover checks (bodies
two or more apart): the judge does not take our word for which pairs can touch. The fixed base
link is left out against the scene, as in our check.

A path is judged at the same kind of samples as ``arm_collision`` but ``refine`` times denser.
Only the judge imports ``pybullet``.
"""
from __future__ import annotations

import math

import numpy as np

from ..constants import SPACING
from .panda import FINGER_OPENING, N_JOINTS, panda, urdf_path
from .panda_spheres import frame_bodies, panda_spheres, segment_speed
from .scene import Scene


def _quat_xyzw(R: np.ndarray) -> list:
    """Rotation matrix (3, 3) -> pybullet's quaternion (x, y, z, w)."""
    import torch

    from .so3 import matrix_to_quat
    w, x, y, z = matrix_to_quat(torch.as_tensor(R, dtype=torch.float64)[None])[0].tolist()
    return [x, y, z, w]


class PandaMeshJudge:
    """pybullet's verdict on configurations and joint paths in one scene (unbatched)."""

    def __init__(self, scene: Scene):
        try:
            import pybullet as p
        except ImportError as e:                                    # pragma: no cover
            raise ImportError("the mesh judge needs pybullet (the 'arm' extra)") from e
        s = scene.to_numpy()
        if s.is_batched:
            raise ValueError("PandaMeshJudge takes one unbatched scene")
        self.p = p
        self.cid = p.connect(p.DIRECT)
        self.robot = p.loadURDF(urdf_path(), useFixedBase=True, physicsClientId=self.cid)
        names, parent = {}, {}
        for j in range(p.getNumJoints(self.robot, physicsClientId=self.cid)):
            info = p.getJointInfo(self.robot, j, physicsClientId=self.cid)
            names[info[12].decode()] = j                 # child link name -> link index
            parent[j] = info[16]
            if info[1].decode().startswith("panda_finger_joint"):
                p.resetJointState(self.robot, j, FINGER_OPENING, physicsClientId=self.cid)
        m = panda()
        self.joints = [names[m.frame_names[int(np.argmax(m.qindex == j))]] for j in range(N_JOINTS)]
        body = frame_bodies()
        links = {f: names.get(n, -1) for f, n in enumerate(m.frame_names)            # frame -> link (-1 base)
                 if (n in names or m.parent[f] < 0)
                 and p.getCollisionShapeData(self.robot, names.get(n, -1), physicsClientId=self.cid)}
        self.link_body = {links[f]: int(body[f]) for f in links}        # pybullet link -> rigid body 0..7
        self.link_name = {links[f]: m.frame_names[f] for f in links}
        self.self_pairs = [(links[a], links[b]) for a in links for b in links
                           if a < b and body[a] != body[b]
                           and parent.get(links[b]) != links[a] and parent.get(links[a]) != links[b]]
        self.obstacles = []
        for c, r in zip(s.sphere_centers, s.sphere_radii):
            shape = p.createCollisionShape(p.GEOM_SPHERE, radius=float(r), physicsClientId=self.cid)
            self.obstacles.append(p.createMultiBody(0, shape, basePosition=list(map(float, c)),
                                                    physicsClientId=self.cid))
        for c, h, R in zip(s.box_centers, s.box_half_extents, s.box_rotations):
            shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=list(map(float, h)),
                                           physicsClientId=self.cid)
            self.obstacles.append(p.createMultiBody(0, shape, basePosition=list(map(float, c)),
                                                    baseOrientation=_quat_xyzw(R), physicsClientId=self.cid))

    def close(self) -> None:
        if self.cid is not None:
            self.p.disconnect(self.cid)
            self.cid = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _set(self, q) -> None:
        q = panda().check("q", q)
        for j, v in zip(self.joints, q):
            self.p.resetJointState(self.robot, j, float(v), physicsClientId=self.cid)

    def self_contact(self, q) -> float:
        """The deepest contact between two judged links at q (7,), in metres (negative: in contact;
        0.0 when none touches)."""
        self._set(q)
        p, cid = self.p, self.cid
        return min([min([c[8] for c in p.getClosestPoints(self.robot, self.robot, 0.0, linkIndexA=a,
                                                           linkIndexB=b, physicsClientId=cid)], default=0.0)
                    for a, b in self.self_pairs], default=0.0)

    def collides(self, q) -> bool:
        """Whether the meshes at configuration q (7,) touch an obstacle or each other."""
        p, cid = self.p, self.cid
        self._set(q)
        for ob in self.obstacles:          # c[3]: the robot's link (-1, the fixed base, is left out)
            contacts = p.getClosestPoints(self.robot, ob, 0.0, physicsClientId=cid)
            if any(c[8] < 0 and c[3] >= 0 for c in contacts):
                return True
        for a, b in self.self_pairs:
            if any(c[8] < 0 for c in p.getClosestPoints(self.robot, self.robot, 0.0, linkIndexA=a,
                                                        linkIndexB=b, physicsClientId=cid)):
                return True
        return False

    def path_collides(self, path, spacing: float = SPACING, refine: int = 2) -> bool:
        """Whether any sample of the joint path (N, 7) collides, the path split as in
        ``arm_collision`` at ``spacing / refine``."""
        P = np.asarray(path, np.float64)
        reach = np.ascontiguousarray(panda_spheres().reach)
        if self.collides(P[0]):
            return True
        for a, b in zip(P[:-1], P[1:]):
            n = max(1, math.ceil(refine * segment_speed(a, b, reach) / spacing))
            for k in range(1, n + 1):
                if self.collides(a + (k / n) * (b - a)):
                    return True
        return False

"""State spaces: what one waypoint is, how it moves on its manifold and under rigid motions.

In the manner of a Riemannian-flow-matching ``Manifold``, each space gives

    expmap(x, u)   the point reached from x along the tangent vector u
    logmap(x, y)   the tangent vector at x pointing to y (expmap(x, logmap(x, y)) = y)
    projx(x)       the nearest point of the manifold (unit quaternions renormalised)
    geodesic(s, g, n)   n states evenly spaced from s to g, endpoints exact

and the group action of a rigid motion T = (Q, tau) of the workspace: ``act`` on states,
``turn`` on tangent vectors and frame features (both are stacks of free 3-vectors).

Evaluation asks the space, never a shape: ``clearance(paths (B, N, dim), env (B,), scene)`` is
the dense check against a stacked scene (negative exactly on collision), ``geodesic`` is the
trivial floor (``floor_name``), ``path_coordinates`` what a path's length and roughness are
measured on (positions; the arm's joint angles), ``expert()`` the classical planner that makes
the data and is every fallback, ``heldout_problems`` / ``training_pairs`` / ``problem_pairs`` the
benchmark's problems for this robot. Those reach into benchmark and planners, above geometry, so they are
imported when called.

    Euclidean3   the point mass: x = p in R^3, tangent = velocity (3)
    SE3Poses     the rigid body: x = (p, q) in R^3 x S^3 (unit quaternion, q ~ -q), tangent =
                 (v, omega) with omega the *spatial* angular velocity, exp(x, u) = (p + v,
                 exp(omega) q); a motion acts by (p, q) -> (Q p + tau, Q q).
    ArmJoints    the Franka Panda: x = q in the box of joint limits in R^7, tangent = dq (7);
                 only a turn Rz(theta) about the base axis acts: q1 -> q1 + theta (partial).

A frame (``lit_symplan.frames``) maps positions as points and turns the rest by its rotation
R; ``frame_features`` / ``endpoint_features`` say what the network sees beyond the positions,
and ``geometry_points`` where in the frame the robot reads the local geometry (paper Sec. 5.3):
the point itself, or the body's ``geometry_point_count`` sphere centres.
"""
from __future__ import annotations

import numpy as np
import torch

from ..constants import N_WAYPOINTS, ROBOT_RADIUS, SPACING
from .body import L_BODY_OFFSETS, sphere_centers
from .poses import POSE_DIM, check_poses
from .poses import _torch as pose_tensor
from .sdf import check_endpoints_free
from .se3 import apply_points, quat_to_matrix
from .so3 import matrix_to_quat, quat_conj, quat_exp, quat_log, quat_mul, quat_normalize, random_quaternion
from .validate import check_in_workspace


def turn(Q: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """Rotate every 3-vector packed in the last dim of v (..., 3m) by Q (B, 3, 3), v (B, ..., 3m)."""
    w = v.unflatten(-1, (-1, 3))
    return torch.einsum("bij,b...j->b...i", Q, w).flatten(-2)


def per_vector(fn, v: torch.Tensor) -> torch.Tensor:
    """fn applied to each 3-vector block of v (..., 3m); a single block is passed through whole."""
    if v.shape[-1] == 3:
        return fn(v)
    return torch.cat([fn(b) for b in v.split(3, -1)], -1)


def rotation_features(M: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) -> (..., 6): the first two columns (the third is their cross product)."""
    return torch.cat([M[..., :, 0], M[..., :, 1]], -1)


class StateSpace:
    """Base class; see the module docstring. Subclasses set the four sizes and the maps."""

    name: str = ""
    dim: int = 3             # numbers per state
    tangent_dim: int = 3     # numbers per velocity
    feature_dim: int = 3     # numbers per waypoint the network sees in a frame
    query_dim: int = 0       # numbers the endpoints add to a frame's conditioning
    geometry_point_count: int = 1   # points per waypoint at which local geometry is read
    uses_rho: bool = True           # the robot's size is the scenes' rho (not the arm's: its spheres)

    def expmap(self, x: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    def logmap(self, x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    def projx(self, x: torch.Tensor) -> torch.Tensor:
        return x

    def interpolate(self, x0: torch.Tensor, x1: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        """The geodesic from x0 to x1 at t (broadcastable to x0[..., :1]): exp_x0(t log_x0(x1))."""
        return self.expmap(x0, t * self.logmap(x0, x1))

    def geodesic(self, start: torch.Tensor, goal: torch.Tensor, n: int) -> torch.Tensor:
        """start, goal (B, dim) -> (B, n, dim) evenly spaced, endpoints exact."""
        tau = torch.linspace(0, 1, n, dtype=start.dtype, device=start.device)[None, :, None]
        return pin(self.interpolate(start[:, None], goal[:, None], tau), start, goal)

    def scale_tangent(self, u: torch.Tensor, linear: float, angular: float) -> torch.Tensor:
        """u with its linear part times ``linear`` and its angular part (if any) times ``angular``."""
        return linear * u

    def position(self, x: torch.Tensor) -> torch.Tensor:
        return x[..., :3]

    def path_coordinates(self, x):
        """The coordinates (..., c) in which a path's length and roughness are measured
        (``eval.shape``, ``planners.quality``): the workspace position (a pose's reference point)."""
        return self.position(x)

    def act(self, Q: torch.Tensor, tau: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
        """T = (Q (B,3,3), tau (B,3)) on states (B, ..., dim)."""
        raise NotImplementedError

    def random_states(self, generator: torch.Generator, positions: torch.Tensor) -> torch.Tensor:
        """States at these positions (..., 3), random in everything else (property tests)."""
        return positions

    def frame_features(self, p_f: torch.Tensor, x: torch.Tensor, R: torch.Tensor) -> torch.Tensor:
        """What the network sees of waypoints x (B, N, dim) whose positions the frame put at p_f."""
        return p_f

    def endpoint_features(self, start: torch.Tensor, goal: torch.Tensor, R: torch.Tensor) -> torch.Tensor:
        """(B, query_dim): the endpoints' non-positional part, turned by the frame's R (B,3,3)."""
        return start.new_zeros(start.shape[0], 0)

    def geometry_points(self, x_f: torch.Tensor) -> torch.Tensor:
        """Frame features (B, N, feature_dim) -> (B, N, geometry_point_count, 3): the points, in
        the same frame, at which the robot occupying each waypoint reads the scene's sdf."""
        return x_f[..., None, :3]

    # ------------------------------------------------------------------ the body in the world
    # Where the robot is (float64 numpy, world frame): the points its collision check reads, each
    # with a sphere radius, and the map back from forces on those points to the space's tangent.
    # Cost guidance and CHOMP in the space's coordinates are written once on these.
    def body_points(self, x) -> np.ndarray:
        """States (..., dim) -> (..., K, 3): the centres of the robot's K collision spheres."""
        return np.asarray(x, np.float64)[..., None, :3]

    def body_radii(self, rho: float = ROBOT_RADIUS) -> np.ndarray:
        """(K,): each body point's sphere radius (``rho`` for the spaces whose robot is sized by it)."""
        return np.full(1, float(rho))

    def pull_back(self, x, G) -> np.ndarray:
        """Forces G (..., K, 3) on the body points at states x (..., dim) -> (..., tangent_dim):
        J^T G with J the derivative of ``body_points(expmap(x, u))`` in u at u = 0, so that a cost
        of the body points has this tangent gradient."""
        return np.asarray(G, np.float64)[..., 0, :]

    def collision_cost(self, x, arrays, kind: int, param: float, rho: float = ROBOT_RADIUS,
                       self_eps: float = 0.0):
        """States x (B, M, dim) against a batched scene (``compiled.batched_scene_arrays``, B rows)
        -> (cost (B, M), tangent gradient (B, M, tangent_dim)): the point cost ``kind`` of
        ``geometry.point_costs`` (the guidance hinge at margin ``param``, CHOMP's at eps ``param``)
        summed over the body points, carried to the tangent by ``pull_back``. ``self_eps`` > 0 adds
        CHOMP's cost of the robot against itself at that eps, for a robot that can touch itself."""
        from .point_costs import point_cost_rows
        x = np.asarray(x, np.float64)
        cost, G = point_cost_rows(np.ascontiguousarray(self.body_points(x)), self.body_radii(rho), *arrays,
                                  int(kind), float(param))
        return cost, self.pull_back(x, G)

    def clamp(self, x) -> np.ndarray:
        """States (..., dim) moved into the space's bounds, if it has any (the arm's joint limits)."""
        return np.asarray(x, np.float64)

    #: whether the robot can collide with itself (``collision_cost``'s ``self_eps`` has an effect)
    touches_itself: bool = False

    def bounds(self):
        """(lower, upper) (dim,) float64: the box the states must stay in (the dense check fails a
        path that leaves it), or None for a space without one."""
        return None

    def limits_cost(self, x, margin: float):
        """States x (..., dim) -> (cost (...), tangent gradient (..., tangent_dim)) of the hinge on
        leaving the box of ``bounds`` by less than ``margin`` to spare,

            C(x) = sum_j max(0, lower_j + margin - x_j) + max(0, x_j - upper_j + margin),

        zero inside the box shrunk by ``margin``, gradient -1 / +1 on each coordinate past it (0 at
        the kink). Written for a space whose states are their coordinates (exp(x, u) = x + u, the
        joint angles); ValueError for a space without bounds."""
        b = self.bounds()
        if b is None:
            raise ValueError(f"{self!r} has no bounds for a limits cost")
        if self.dim != self.tangent_dim:
            raise NotImplementedError(f"{self!r}: the limits hinge is written for exp(x, u) = x + u")
        x = np.asarray(x, np.float64)
        below = np.maximum(b[0] + margin - x, 0.0)
        above = np.maximum(x - b[1] + margin, 0.0)
        return (below + above).sum(-1), (above > 0).astype(np.float64) - (below > 0)

    def view_points(self, x) -> np.ndarray:
        """States (..., dim) -> (..., 3): the workspace curve a 3D view draws (the position)."""
        return np.asarray(self.position(np.asarray(x, np.float64)))

    def check(self, name: str, x) -> None:
        """ValueError naming ``name`` unless x (..., dim) are states inside the workspace."""
        check_in_workspace(name, x)

    def check_endpoints_free(self, scene, start, goal) -> None:
        """ValueError if the robot at a start or goal (Q, dim) overlaps its scene (batched over Q)."""
        check_endpoints_free(scene, start, goal)

    def _check_states_free(self, scene, start, goal, state_clearance, noun: str, measure: str) -> None:
        """``check_endpoints_free`` for a space whose ``state_clearance(x (Q, dim), scene, env)`` gives
        the robot's clearance at single states: ValueError naming the first colliding end."""
        for name, x in (("start", start), ("goal", goal)):
            x = np.asarray(x.detach().cpu() if isinstance(x, torch.Tensor) else x, np.float64)
            x = x.reshape(-1, self.dim)
            c = state_clearance(x, scene, env=np.arange(len(x)) if scene.is_batched else None)
            if np.any(c < 0):
                raise ValueError(f"{name} {noun} {int(np.argmin(c))} is in collision "
                                 f"({measure} {float(np.min(c)):.3g})")

    # ------------------------------------------------------------------ evaluation
    floor_name: str = "geodesic"   # what the trivial floor is called in results and tables

    def clearance(self, paths, env, scene, spacing: float = SPACING, rho: float = ROBOT_RADIUS):
        """Dense clearance of paths (B, N, dim) (float64 numpy), path b in scene env[b] of a
        stacked scene -> (B,): min over the densely resampled path of sdf - rho."""
        raise NotImplementedError

    def _paths(self, paths):
        P = np.ascontiguousarray(paths, dtype=np.float64)
        if P.ndim != 3 or P.shape[-1] != self.dim:
            raise ValueError(f"{self!r}: paths must have shape (B, N, {self.dim}), got {P.shape}")
        return P

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"

    def __eq__(self, other) -> bool:
        return type(self) is type(other)

    def __hash__(self) -> int:
        return hash(type(self))


class Euclidean3(StateSpace):
    """The point mass: a waypoint is its position."""

    name = "r3"

    def expmap(self, x, u):
        return x + u

    def logmap(self, x, y):
        return y - x

    def interpolate(self, x0, x1, t):       # the affine form, as the point-mass models were trained
        return (1 - t) * x0 + t * x1

    def position(self, x):
        return x

    def act(self, Q, tau, x):
        return apply_points(Q, tau, x)

    floor_name = "straight"

    def clearance(self, paths, env, scene, spacing=SPACING, rho=ROBOT_RADIUS):
        from .compiled import clearance_multi  # numba: compiled on first use only
        return clearance_multi(self._paths(paths), env, scene, spacing=spacing, rho=rho)


class SE3Poses(StateSpace):
    """The rigid body: a waypoint is a pose (x, y, z, qw, qx, qy, qz)."""

    name = "se3"
    dim, tangent_dim, feature_dim, query_dim = 7, 6, 9, 12
    geometry_point_count = len(L_BODY_OFFSETS)      # the body's sphere centres

    def expmap(self, x, u):
        q = quat_normalize(quat_mul(quat_exp(u[..., 3:]), x[..., 3:]))
        return torch.cat([x[..., :3] + u[..., :3], q], -1)

    def logmap(self, x, y):
        return torch.cat([y[..., :3] - x[..., :3], quat_log(quat_mul(y[..., 3:], quat_conj(x[..., 3:])))], -1)

    def projx(self, x):
        return torch.cat([x[..., :3], x[..., 3:] / torch.linalg.norm(x[..., 3:], dim=-1, keepdim=True)], -1)

    def scale_tangent(self, u, linear, angular):
        return torch.cat([linear * u[..., :3], angular * u[..., 3:]], -1)

    def act(self, Q, tau, x):
        qQ = matrix_to_quat(Q).reshape(Q.shape[0], *([1] * (x.dim() - 2)), 4)
        q = quat_mul(qQ.expand(*x.shape[:-1], 4), x[..., 3:])
        return torch.cat([apply_points(Q, tau, x[..., :3]), q], -1)

    def random_states(self, generator, positions):
        q = random_quaternion(generator, positions.shape[:-1], dtype=positions.dtype)
        return torch.cat([positions, q], -1)

    def frame_features(self, p_f, x, R):
        return torch.cat([p_f, rotation_features(R[:, None] @ quat_to_matrix(x[..., 3:]))], -1)

    def endpoint_features(self, start, goal, R):
        return torch.cat([rotation_features(R @ quat_to_matrix(q[:, 3:])) for q in (start, goal)], -1)

    def geometry_points(self, x_f):
        """The five sphere centres p_f + M_f o_j (B, N, 5, 3), M_f = [c1 c2 c1 x c2] rebuilt from
        the frame features (p_f, c1, c2) of ``frame_features``; a rigid motion of the frame moves
        them as points, so the sdf there is invariant and its gradient turns with the frame."""
        c1, c2 = x_f[..., 3:6], x_f[..., 6:9]
        M_f = torch.stack([c1, c2, torch.linalg.cross(c1, c2)], -1)           # (B, N, 3, 3) columns
        return sphere_centers(x_f[..., :3], M_f)

    def _rotations(self, x):
        return quat_to_matrix(torch.as_tensor(np.asarray(x, np.float64)[..., 3:])).numpy()

    def body_points(self, x):
        """The body's five sphere centres p + R(q) o_j (..., 5, 3)."""
        x = np.asarray(x, np.float64)
        return sphere_centers(x[..., :3], self._rotations(x))

    def body_radii(self, rho=ROBOT_RADIUS):
        return np.full(self.geometry_point_count, float(rho))

    def pull_back(self, x, G):
        """(v, omega) = (sum_j G_j, sum_j (R o_j) x G_j): exp(x, u) moves c_j by v + omega x R o_j
        (omega the spatial angular velocity of ``expmap``)."""
        G = np.asarray(G, np.float64)
        r = np.einsum("...ij,kj->...ki", self._rotations(x), L_BODY_OFFSETS)
        return np.concatenate([G.sum(-2), np.cross(r, G).sum(-2)], -1)

    def check(self, name, x):
        check_poses(name, x)
        check_in_workspace(name, x[..., :3])

    def check_endpoints_free(self, scene, start, goal) -> None:
        """ValueError if the body at a start or goal pose (Q, 7) overlaps its scene (batched over Q)."""
        from .pose_collision import body_clearance
        self._check_states_free(scene, start, goal, body_clearance, "pose", "body clearance")

    def clearance(self, paths, env, scene, spacing=SPACING, rho=ROBOT_RADIUS):
        from .pose_collision import pose_clearance_multi
        return pose_clearance_multi(self._paths(paths), env, scene, spacing=spacing, rho=rho)



def geodesic_trajectory(start, goal, n: int = N_WAYPOINTS):
    """start, goal (..., 7) -> (..., n, 7): the space's geodesic (``SE3Poses.geodesic``, the
    one implementation), checked and shaped for numpy or torch callers (numpy in, numpy out)."""
    s, was_np = pose_tensor(start)
    g, _ = pose_tensor(goal)
    check_poses("start", s)
    check_poses("goal", g)
    lead = s.shape[:-1]
    x = SE3Poses().geodesic(s.reshape(-1, POSE_DIM), g.to(s.dtype).reshape(-1, POSE_DIM), n)
    x = x.reshape(*lead, n, POSE_DIM)
    return x.numpy() if was_np else x


class ArmJoints(StateSpace):
    """The Franka Panda in joint space: a waypoint is q (7,) in radians, inside the box of the
    URDF's joint limits (``geometry.panda``); the tangent is dq (7,), exp(q, u) = q + u.

    No rigid motion of the workspace acts on joint angles, except a turn by theta about the
    base's z axis, which the first joint absorbs: ``act`` takes only those (tau = 0, Q = Rz(theta))
    and adds theta to q1. The result can leave q1's limits: the action is partial, and ``act``
    does not clip (a caller that needs a configuration checks ``check``). Clearance, the floor
    (straight joint-space interpolation), the expert (``planners.arm_expert``) and the problems
    (``benchmark.arm_problems`` on ``benchmark.tabletop``) are the arm's; the scenes' other
    spaces' ``rho`` plays no role (the arm's spheres carry their own radii). Needs the ``arm``
    extra when a method that loads the URDF is called.
    """

    name = "panda"
    dim, tangent_dim, feature_dim, query_dim = 7, 7, 7, 0
    uses_rho = False

    def expmap(self, x, u):
        return x + u

    def logmap(self, x, y):
        return y - x

    def interpolate(self, x0, x1, t):
        return (1 - t) * x0 + t * x1

    def position(self, x):
        raise ValueError("ArmJoints states are joint angles: they have no workspace position")

    def path_coordinates(self, x):
        """Length and roughness of an arm path are measured on its joint angles (rad)."""
        return x

    @staticmethod
    def yaw(Q: torch.Tensor, tau: torch.Tensor, atol: float = 1e-9) -> torch.Tensor:
        """theta (B,) of motions T = (Q = Rz(theta), tau = 0); ValueError for any other motion."""
        ez = Q.new_tensor([0.0, 0.0, 1.0])
        if (torch.any(tau.abs() > atol) or torch.any((Q[..., :, 2] - ez).abs() > atol)
                or torch.any((Q[..., 2, :] - ez).abs() > atol)):
            raise ValueError("only turns about the base's z axis (Q = Rz(theta), tau = 0) act on joint "
                             "angles")
        return torch.atan2(Q[..., 1, 0], Q[..., 0, 0])

    def act(self, Q, tau, x):
        theta = self.yaw(Q, tau).reshape(Q.shape[0], *([1] * (x.dim() - 1)))
        return torch.cat([x[..., :1] + theta, x[..., 1:]], -1)

    @property
    def geometry_point_count(self) -> int:
        """The cover's spheres that move with the arm (37 of 40; loads the URDF on first use)."""
        from .panda_spheres import panda_spheres
        return int(panda_spheres().moving.sum())

    def geometry_points(self, x_f):
        """Frame joint angles (B, N, 7) -> (B, N, S, 3): the moving spheres' centres by forward
        kinematics (numba, not differentiated: local geometry is an input). In the base-yaw frame
        q1 is shifted by -theta and the scene turned by Rz(-theta); the base axis is the world z
        axis, so these centres are the world's turned by the same Rz(-theta): the sdf there is
        invariant and its gradient turns with the frame."""
        from .arm_collision import moving_sphere_centres
        pts = moving_sphere_centres(x_f.detach().cpu().double().numpy())
        return torch.as_tensor(pts, dtype=x_f.dtype, device=x_f.device)

    def body_points(self, x):
        """The S moving spheres' centres (..., S, 3) (the fixed base's are not checked against the scene)."""
        from .arm_collision import moving_sphere_centres
        return moving_sphere_centres(x)

    def body_radii(self, rho=ROBOT_RADIUS):
        """The moving spheres' own radii (``rho`` is not used)."""
        from .panda_spheres import panda_spheres
        s = panda_spheres()
        return np.ascontiguousarray(s.radius[s.moving], np.float64)

    def pull_back(self, x, G):
        """sum_s J_s^T G_s, J_s = d c_s / dq from the joints' world axes (``arm_jacobian``)."""
        from .arm_jacobian import moving_pull_back
        return moving_pull_back(x, G)

    def collision_cost(self, x, arrays, kind, param, rho=ROBOT_RADIUS, self_eps=0.0):
        """``StateSpace.collision_cost`` in one compiled pass (one forward kinematics per
        configuration, ``arm_jacobian.arm_collision_cost``), with the scene check's self pairs
        at ``self_eps`` > 0; ``rho`` is not used."""
        from .arm_jacobian import arm_collision_cost
        return arm_collision_cost(x, arrays, kind, param, self_eps)

    def clamp(self, x):
        """Clipped to the joint limits."""
        return np.clip(np.asarray(x, np.float64), *self.bounds())

    touches_itself = True      # the self pairs of the scene check (``arm_collision``)

    def bounds(self):
        """The URDF's joint limits (radians), in world joint angles: a frame's shifted q1 is not a
        configuration (``frames.base_yaw``), so limits are read on world states only."""
        from .panda import panda
        m = panda()
        return m.lower, m.upper

    def view_points(self, x):
        """The end effector's path: the grasp target between the fingers, by forward kinematics."""
        from .panda import panda
        m = panda()
        return m.fk(x)[..., m.frame("panda_grasptarget"), :3, 3]

    def random_states(self, generator, positions):
        from .panda import panda
        m = panda()
        lo, hi = (torch.as_tensor(v, dtype=positions.dtype) for v in (m.lower, m.upper))
        u = torch.rand(*positions.shape[:-1], self.dim, generator=generator, dtype=positions.dtype)
        return lo + u * (hi - lo)

    def check(self, name, x):
        from .panda import panda
        x = x.detach().cpu().numpy() if isinstance(x, torch.Tensor) else x
        panda().check(name, x)

    def check_endpoints_free(self, scene, start, goal) -> None:
        """ValueError if the arm at a start or goal (Q, 7) collides (batched over Q)."""
        from .arm_collision import configuration_clearance
        self._check_states_free(scene, start, goal, configuration_clearance, "configuration", "clearance")

    floor_name = "straight"

    def clearance(self, paths, env, scene, spacing=SPACING, rho=ROBOT_RADIUS):
        """Dense clearance of joint paths (B, N, 7) (``arm_collision``); ``rho`` is not used."""
        from .arm_collision import arm_clearance_multi
        return arm_clearance_multi(self._paths(paths), env, scene, spacing=spacing)


def pin(x: torch.Tensor, start: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
    """Set x[:, 0] = start and x[:, -1] = goal exactly (out of place)."""
    x = x.clone()
    x[:, 0], x[:, -1] = start, goal
    return x


SPACES = {s.name: s for s in (Euclidean3(), SE3Poses(), ArmJoints())}


def space_named(name: str) -> StateSpace:
    """The state space called ``name`` ("r3", "se3", "panda"); ValueError naming the known ones otherwise."""
    if name not in SPACES:
        raise ValueError(f"unknown state space {name!r}; known: {sorted(SPACES)}")
    return SPACES[name]

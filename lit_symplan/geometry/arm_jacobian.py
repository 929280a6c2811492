"""Derivatives of the Panda's sphere cover with respect to the joint angles (numba): what carries
a workspace force on the spheres to joint space, for cost guidance and CHOMP on the arm.

For sphere s on the chain below revolute joint j (world axis w_j through the origin o_j, both
from the forward kinematics ``panda.fk_frames``), turning q_j moves the centre by

    d c_s / d q_j = w_j x (c_s - o_j),     and 0 for the joints not above s,

so a force G_s (3,) on each sphere pulls back to sum_s J_s^T G_s (7,). The self pairs of the
scene check (``panda_spheres.self_pairs``) give the same with the pair's distance
|c_a - c_b| - r_a - r_b in CHOMP's cost (``point_costs.chomp_cost``), and link 5 against the wrist
its tabled distance (``wrist_table.interpolate``: bilinear in (q6, q7), so its gradient is the
table's slopes, on q6 and q7 alone).
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from .arm_collision import arm_arrays, arm_groups, group_centres, sphere_centres
from .compiled import box_distance, nearest_gradient, nearest_obstacle, sphere_distance
from .panda import N_JOINTS
from .point_costs import chomp_cost, point_cost
from .wrist_table import interpolate

_JIT = dict(cache=True, fastmath=False)


@nb.njit(**_JIT)
def sphere_jacobian_row(s, parent, qindex, axis, frame, T, W, J):
    """J[s] (7, 3) <- d c_s / d q_j for sphere s, from the frames T and its centre W[s]."""
    for j in range(N_JOINTS):
        J[s, j, 0] = 0.0
        J[s, j, 1] = 0.0
        J[s, j, 2] = 0.0
    f = frame[s]
    while f >= 0:
        j = qindex[f]
        if j >= 0:
            wx = T[f, 0, 0] * axis[f, 0] + T[f, 0, 1] * axis[f, 1] + T[f, 0, 2] * axis[f, 2]
            wy = T[f, 1, 0] * axis[f, 0] + T[f, 1, 1] * axis[f, 1] + T[f, 1, 2] * axis[f, 2]
            wz = T[f, 2, 0] * axis[f, 0] + T[f, 2, 1] * axis[f, 1] + T[f, 2, 2] * axis[f, 2]
            rx, ry, rz = W[s, 0] - T[f, 0, 3], W[s, 1] - T[f, 1, 3], W[s, 2] - T[f, 2, 3]
            J[s, j, 0] = wy * rz - wz * ry
            J[s, j, 1] = wz * rx - wx * rz
            J[s, j, 2] = wx * ry - wy * rx
        f = parent[f]


@nb.njit(**_JIT)
def sphere_jacobian(q, parent, static, kind, qindex, axis, held, frame, centre, T, W, J):
    """W (S, 3) <- the sphere centres at q (7,), J (S, 7, 3) <- d c_s / d q_j; T (F, 4, 4) scratch."""
    sphere_centres(q, parent, static, kind, qindex, axis, held, frame, centre, T, W)
    for s in range(frame.shape[0]):
        sphere_jacobian_row(s, parent, qindex, axis, frame, T, W, J)


@nb.njit(**_JIT)
def _pull_back(Q, G, keep, parent, static, kind, qindex, axis, held, frame, centre):
    M = Q.shape[0]
    out = np.zeros((M, N_JOINTS))
    T = np.empty((parent.shape[0], 4, 4))
    W = np.empty((frame.shape[0], 3))
    J = np.empty((frame.shape[0], N_JOINTS, 3))
    for m in range(M):
        sphere_jacobian(Q[m], parent, static, kind, qindex, axis, held, frame, centre, T, W, J)
        for k in range(keep.shape[0]):
            s = keep[k]
            for j in range(N_JOINTS):
                out[m, j] += J[s, j, 0] * G[m, k, 0] + J[s, j, 1] * G[m, k, 1] + J[s, j, 2] * G[m, k, 2]
    return out


#: a culling bound must clear its threshold by this much (far above the bounds' rounding)
_CULL_SLACK = 1e-9


@nb.njit(**_JIT)
def _jacobian_of(s, done, parent, qindex, axis, frame, T, W, J):
    """J[s] on first use at this configuration (done (S,) marks the rows computed)."""
    if not done[s]:
        sphere_jacobian_row(s, parent, qindex, axis, frame, T, W, J)
        done[s] = True


@nb.njit(**_JIT)
def collision_cost_rows(Q, kind_cost, param, self_eps, parent, static, kind, qindex, axis, held, frame,
                        centre, radius, moving, pairs, wtab, wpar, group, gframe, gcentre, gradius, sc, sr,
                        bc, bh, br, ns, nbx):
    """Q (B, M, 7), batched scene arrays (rows B) -> cost (B, M), joint gradient (B, M, 7): the
    point cost ``kind_cost`` (``point_costs``) of every moving sphere against the scene, one
    forward kinematics per configuration; with self_eps > 0 also CHOMP's self-contact cost at that
    eps (the sphere pairs and the wrist term, ``_self_terms_at``).

    Both point costs are zero at a clearance of ``param`` or more, so an obstacle is measured
    against a group's spheres (``arm_collision.arm_groups``) only when its distance to the group's
    centre, less the group's radius, is below ``param``: a skipped obstacle is beyond the threshold
    for every sphere of the group (sdf is 1-Lipschitz), so it is never a sphere's nearest where
    the cost is not zero, and cost and gradient are those of measuring every obstacle (summed in
    the same order: bit-equal). Without self pairs a sphere's Jacobian is computed only when its
    cost is not zero (the guidance hinge: most spheres are clear); with them every row is (most
    of CHOMP's pairs are within its eps)."""
    B, M = Q.shape[0], Q.shape[1]
    S, G = frame.shape[0], gframe.shape[0]
    cost = np.zeros((B, M))
    grad = np.zeros((B, M, N_JOINTS))
    T = np.empty((parent.shape[0], 4, 4))
    W = np.empty((S, 3))
    C = np.empty((G, 3))
    J = np.empty((S, N_JOINTS, 3))
    done = np.zeros(S, np.bool_)
    alive = np.zeros((G, sc.shape[1] + bc.shape[1]), np.bool_)
    g = np.empty(3)
    gm = np.zeros(G, np.bool_)                  # the groups of moving spheres (the scene's terms)
    for s in range(S):
        gm[group[s]] = gm[group[s]] or moving[s]
    for b in range(B):
        # the row's views once: a view made per call costs more than a distance
        scb, srb, bcb, bhb, brb, nsb, nbb = sc[b], sr[b], bc[b], bh[b], br[b], ns[b], nbx[b]
        for m in range(M):
            sphere_centres(Q[b, m], parent, static, kind, qindex, axis, held, frame, centre, T, W)
            group_centres(T, gframe, gcentre, C)
            done[:] = False
            if self_eps > 0.0:             # the self pairs (CHOMP): most are within eps, every row is used
                for s in range(S):
                    sphere_jacobian_row(s, parent, qindex, axis, frame, T, W, J)
                done[:] = True
            for k in range(G):
                if gm[k]:
                    x, y, z, cut = C[k, 0], C[k, 1], C[k, 2], gradius[k] + param + _CULL_SLACK
                    for i in range(nsb):
                        alive[k, i] = sphere_distance(x, y, z, scb, srb, i) < cut
                    for i in range(nbb):
                        alive[k, nsb + i] = box_distance(x, y, z, bcb, bhb, brb, i) < cut
            for s in range(S):
                if moving[s]:
                    d = _sdf_grad_alive(W[s, 0], W[s, 1], W[s, 2], scb, srb, bcb, bhb, brb, nsb, nbb, alive,
                                        group[s], g)
                    c, dc = point_cost(d, radius[s], kind_cost, param)
                    if dc != 0.0:
                        cost[b, m] += c
                        _jacobian_of(s, done, parent, qindex, axis, frame, T, W, J)
                        for j in range(N_JOINTS):
                            grad[b, m, j] += dc * (g[0] * J[s, j, 0] + g[1] * J[s, j, 1] + g[2] * J[s, j, 2])
            if self_eps > 0.0:
                cost[b, m] += _self_terms_at(Q[b, m], W, J, self_eps, pairs, radius, wtab, wpar, grad[b, m])
    return cost, grad


@nb.njit(**_JIT)
def _sdf_grad_alive(x, y, z, sc, sr, bc, bh, br, ns, nbx, alive, k, out):
    """``compiled.sdf_grad_point`` over the obstacles alive[k] marks (the same order, the first
    minimiser on ties): the scene's sdf and gradient wherever the minimiser is alive; inf when
    none is."""
    best, arg = nearest_obstacle(x, y, z, sc, sr, bc, bh, br, ns, nbx, alive[k])
    nearest_gradient(arg, x, y, z, sc, bc, bh, br, ns, out)
    return best


@nb.njit(**_JIT)
def _self_terms_at(q, W, J, eps, pairs, radius, wtab, wpar, grad):
    """CHOMP's cost of the self pairs given the centres W and Jacobians J, and of the wrist term's
    interpolated distance at q (7,) (none for an empty wtab); its gradient added to grad (7,)."""
    total = 0.0
    if wtab.shape[0] > 0:
        d, d6, d7 = interpolate(q[5], q[6], wtab, wpar)
        c, dc = chomp_cost(d, eps)
        total += c
        grad[5] += dc * d6
        grad[6] += dc * d7
    for p in range(pairs.shape[0]):
        a, b = pairs[p, 0], pairs[p, 1]
        dx, dy, dz = W[a, 0] - W[b, 0], W[a, 1] - W[b, 1], W[a, 2] - W[b, 2]
        n = math.sqrt(dx * dx + dy * dy + dz * dz)
        c, dc = chomp_cost(n - radius[a] - radius[b], eps)
        total += c
        if dc != 0.0 and n > 0.0:
            for j in range(N_JOINTS):
                grad[j] += dc * (dx * (J[a, j, 0] - J[b, j, 0]) + dy * (J[a, j, 1] - J[b, j, 1])
                                 + dz * (J[a, j, 2] - J[b, j, 2])) / n
    return total


def _flat(q) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(q, np.float64).reshape(-1, N_JOINTS))


def moving_pull_back(q, G) -> np.ndarray:
    """Configurations q (..., 7), forces G (..., S, 3) on the S moving spheres (in the order of
    ``arm_collision.moving_sphere_centres``) -> (..., 7): sum_s J_s^T G_s."""
    parent, static, kind, qindex, axis, held, frame, centre, _, moving = arm_arrays()[:10]
    keep = np.flatnonzero(moving).astype(np.int64)
    lead = np.shape(q)[:-1]
    Gf = np.ascontiguousarray(np.asarray(G, np.float64).reshape(-1, len(keep), 3))
    out = _pull_back(_flat(q), Gf, keep, parent, static, kind, qindex, axis, held, frame, centre)
    return out.reshape(*lead, N_JOINTS)


def arm_collision_cost(q, arrays, kind: int, param: float, self_eps: float = 0.0):
    """Configurations q (B, M, 7), batched scene arrays of B rows -> (cost (B, M), grad (B, M, 7))
    of ``collision_cost_rows``."""
    robot = arm_arrays()[:13]            # all but reach: the kinematics, the cover, the wrist table
    Q = np.ascontiguousarray(np.asarray(q, np.float64))
    return collision_cost_rows(Q, int(kind), float(param), float(self_eps), *robot, *arm_groups(), *arrays)

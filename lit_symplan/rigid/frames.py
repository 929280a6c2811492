"""Frames acting on poses: positions as points, orientations by left multiplication with R.

A point frame (``lit_symplan.frames``: World, QueryConditioned, Translation, Reduced) is a rigid
map Phi(p) = R p + c of the workspace. On a pose (p, M) (M the rotation matrix of q) it acts as

    Phi(p, M) = (R p + c, R M),

so the body's sphere centres move as points, c_j -> Phi(c_j). ``PoseFrame(frame)`` reads R and
c off the point frame itself (it maps the probe points 0, e1, e2, e3), so every point frame is
reused unchanged and the reduction removes the same five degrees of freedom it removes for the
point mass. What the network sees per waypoint is 9 numbers, [Phi(p), R M e1, R M e2] (two
columns of R M; the third is their cross product), and the query adds the endpoint
orientations R M_s, R M_g (12 numbers) to the point frame's conditioning. Velocities are pairs
(v, omega) of free vectors (omega the spatial angular velocity, dM/dt = [omega]x M), so both
return to the world by R^T alone.

``PoseFrameAveraging(PoseFrame(Reduced()), k)``: the average over the k rolls R_1(2 pi j/k),
which here also turn the endpoint orientations in the conditioning.
"""
from __future__ import annotations

import math

import torch
from torch import nn

from ..frames.averaging import tile_scene
from ..frames.base import Conditioning, Frame
from ..frames.reduced import Reduced
from ..geometry.frames import roll, transform_scene
from ..geometry.scene import Scene
from ..geometry.se3 import quat_to_matrix

POSE_FEATURES = 9         # per waypoint: position (3) + two rotation columns (6)
POSE_VELOCITY = 6         # (v, omega)
ENDPOINT_ORIENTATION_DIM = 12


def rotation_features(M: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) -> (..., 6): the first two columns, each a free vector."""
    return torch.cat([M[..., :, 0], M[..., :, 1]], -1)


def _mv(R, x):
    return torch.einsum("bij,b...j->b...i", R, x)


class PoseFrame(nn.Module):
    """A point frame lifted to poses (see module docstring). Parameter-free."""

    def __init__(self, frame: Frame):
        super().__init__()
        if not isinstance(frame, Frame):
            raise ValueError(f"PoseFrame wraps a lit_symplan.frames.Frame, got {type(frame).__name__}")
        self.frame = frame
        self.cond_dim = frame.cond_dim + ENDPOINT_ORIENTATION_DIM
        self.obstacle_query_dim = frame.obstacle_query_dim

    def motion(self, scene: Scene, start: torch.Tensor, goal: torch.Tensor):
        """The point frame as (R (B,3,3), c (B,3)), scene_f and its conditioning."""
        B = start.shape[0]
        probe = torch.cat([torch.zeros(1, 3, dtype=start.dtype, device=start.device),
                           torch.eye(3, dtype=start.dtype, device=start.device)], 0).expand(B, 4, 3)
        pf, scene_f, cond = self.frame.to_frame(probe, scene, start[:, :3], goal[:, :3])
        c = pf[:, 0]
        R = (pf[:, 1:] - c[:, None]).transpose(1, 2)                 # column i = Phi(e_i) - Phi(0)
        return R, c, scene_f, cond

    def poses_to_frame(self, x: torch.Tensor, R: torch.Tensor, c: torch.Tensor):
        """World poses (B, N, 7) -> (positions_f (B,N,3), rotations_f (B,N,3,3))."""
        p_f = _mv(R, x[..., :3]) + c[:, None]
        M_f = R[:, None] @ quat_to_matrix(x[..., 3:])
        return p_f, M_f

    def to_frame(self, x, scene, start, goal):
        """x (B,N,7) world poses or None -> (features (B,N,9) or None, scene_f, cond, R)."""
        R, c, scene_f, cond = self.motion(scene, start, goal)
        M_s = R @ quat_to_matrix(start[:, 3:])
        M_g = R @ quat_to_matrix(goal[:, 3:])
        q = torch.cat([cond.query, rotation_features(M_s), rotation_features(M_g)], -1)
        cond_p = Conditioning(q, cond.obstacle_query)
        feats = None
        if x is not None:
            p_f, M_f = self.poses_to_frame(x, R, c)
            feats = torch.cat([p_f, rotation_features(M_f)], -1)
        return feats, scene_f, cond_p, R

    @staticmethod
    def from_frame(v_f: torch.Tensor, R: torch.Tensor) -> torch.Tensor:
        """(v_f, omega_f) (B, N, 6) -> world (R^T v_f, R^T omega_f)."""
        Rt = R.transpose(1, 2)
        return torch.cat([_mv(Rt, v_f[..., :3]), _mv(Rt, v_f[..., 3:])], -1)

    def evaluate(self, network, x_t, t, scene, start, goal):
        feats, scene_f, cond, R = self.to_frame(x_t, scene, start, goal)
        return self.from_frame(network(feats, t, scene_f, cond), R)


def roll_pose_features(Q: torch.Tensor, feats: torch.Tensor) -> torch.Tensor:
    """Apply rotations Q (B,3,3) to the three 3-vectors of each waypoint feature (B,N,9)."""
    return torch.cat([_mv(Q, feats[..., 0:3]), _mv(Q, feats[..., 3:6]), _mv(Q, feats[..., 6:9])], -1)


class PoseFrameAveraging(nn.Module):
    """1/k sum_j Q_j^T f(Q_j . task_f), Q_j = R_1(2 pi j / k), on the reduced pose frame.

    The rolls fix the reduced query (positions on the first axis, l unchanged) and act on
    waypoints, obstacles and the endpoint orientations in the conditioning.
    """

    def __init__(self, frame: PoseFrame | None = None, k: int = 8):
        super().__init__()
        frame = PoseFrame(Reduced()) if frame is None else frame
        if not isinstance(frame, PoseFrame) or not isinstance(frame.frame, Reduced):
            raise ValueError("PoseFrameAveraging needs PoseFrame(Reduced()) (the rolls must fix the query)")
        if int(k) < 1:
            raise ValueError(f"PoseFrameAveraging needs k >= 1 rolls, got k={k}")
        self.frame, self.k = frame, int(k)
        self.cond_dim, self.obstacle_query_dim = frame.cond_dim, frame.obstacle_query_dim

    def to_frame(self, x, scene, start, goal):
        return self.frame.to_frame(x, scene, start, goal)

    def from_frame(self, v_f, R):
        return self.frame.from_frame(v_f, R)

    def evaluate(self, network, x_t, t, scene, start, goal):
        feats, scene_f, cond, R = self.frame.to_frame(x_t, scene, start, goal)
        B, k = feats.shape[0], self.k
        th = 2 * math.pi * torch.arange(k, dtype=feats.dtype, device=feats.device) / k
        Qb = roll(th).repeat_interleave(B, 0)                              # (k*B, 3, 3)
        f_k = roll_pose_features(Qb, feats.repeat(k, 1, 1))
        scene_k = transform_scene(tile_scene(scene_f, k), Qb, torch.zeros_like(Qb[..., 0]))
        n0 = cond.query.shape[-1] - ENDPOINT_ORIENTATION_DIM
        q = cond.query.repeat(k, 1)
        ori = q[:, n0:].reshape(k * B, 4, 3)                               # four free vectors
        q = torch.cat([q[:, :n0], _mv(Qb, ori).reshape(k * B, -1)], -1)
        cond_k = Conditioning(q, None if cond.obstacle_query is None else cond.obstacle_query.repeat(k, 1))
        v_k = network(f_k, t.repeat(k), scene_k, cond_k)                   # (k*B, N, 6)
        Qt = Qb.transpose(1, 2)
        v = torch.cat([_mv(Qt, v_k[..., :3]), _mv(Qt, v_k[..., 3:])], -1).reshape(k, B, *v_k.shape[1:]).mean(0)
        return self.frame.from_frame(v, R)

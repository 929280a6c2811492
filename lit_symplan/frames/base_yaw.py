"""Frames for joint-space states (``ArmJoints``): the world frame and the base-yaw reduction.

No rigid motion of the workspace acts on joint angles but the turns Rz(alpha) about the arm's
base axis, which act by q1 -> q1 + alpha (``ArmJoints.act``). The base-yaw frame reads an angle
from the query, theta = (s_1 + g_1) / 2, and undoes it:

    q_f = q - theta e_1,     scene_f = Rz(-theta) scene,     cond = (s - theta e_1, g - theta e_1),

so a turned problem (Rz(alpha) scene, s + alpha e_1, g + alpha e_1) has exactly the same frame
inputs; velocities dq are unchanged by the shift and come back as they are. q1's limits make
the action partial: a turned problem is a problem only while its configurations stay inside
[lower_1, upper_1]. The frame shifts q1 without limits (frame coordinates are numbers, not
configurations) and the network is not shown the limits, so the field is exactly equivariant
for every alpha; the limits are enforced in the world, where the dense check fails any path
that leaves them (``arm_collision``). Since theta is the ends' mean, a frame path between the
ends starts and ends in [-(g_1 - s_1)/2, (g_1 - s_1)/2], well inside any shifted limit range.
``JointWorld`` is the baseline: raw joint angles, the raw scene, (s, g) as conditioning.
"""
from __future__ import annotations

import torch

from ..geometry.frames import scene_to_frame
from ..geometry.spaces import ArmJoints
from .base import Conditioning, Frame, full_precision


def yaw_rotation(theta: torch.Tensor) -> torch.Tensor:
    """Rz(theta) (B, 3, 3) for angles theta (B,)."""
    c, s = torch.cos(theta), torch.sin(theta)
    z, o = torch.zeros_like(theta), torch.ones_like(theta)
    rows = [torch.stack([c, -s, z], -1), torch.stack([s, c, z], -1), torch.stack([z, z, o], -1)]
    return torch.stack(rows, -2)


class JointWorld(Frame):
    """The world frame for joint angles: states, scene and the query (s, g) as they are."""

    cond_dim = 0           # the space's query_dim is 0: the query is the 14 numbers below

    def __init__(self, space=None):
        super().__init__(ArmJoints() if space is None else space)
        if not isinstance(self.space, ArmJoints):
            raise ValueError(f"{type(self).__name__} acts on joint angles (ArmJoints), got {self.space!r}")
        self.cond_dim = 2 * self.space.dim

    def angle(self, start: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        return start.new_zeros(start.shape[0])

    def to_frame(self, x, scene, start, goal):
        """World joint states x (B, N, 7) or None -> (x_f, scene_f, cond (B, 14))."""
        with full_precision(start):
            theta = self.angle(start, goal)                                    # (B,)
            shift = torch.zeros_like(start)
            shift[:, 0] = theta
            R = yaw_rotation(-theta)
            scene_f = scene_to_frame(scene, R, torch.zeros_like(start[:, :3]))
            x_f = None if x is None else x - shift[:, None]
            return x_f, scene_f, Conditioning(torch.cat([start - shift, goal - shift], -1))

    def from_frame(self, v_f, start, goal):
        """Frame velocities dq (B, N, 7) -> world: the shift of q1 leaves velocities as they are."""
        return v_f


class BaseYaw(JointWorld):
    """The base-yaw reduction: theta = (s_1 + g_1) / 2 removed from q1 and from the scene."""

    def angle(self, start, goal):
        return 0.5 * (start[:, 0] + goal[:, 0])

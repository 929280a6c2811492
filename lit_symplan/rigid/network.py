"""The trunk for poses: the point-mass ``DilatedTCN`` with 9 inputs and 6 outputs per waypoint.

Everything between (dilated residual blocks, FiLM on [time, query, obstacle code], the
PointNet encoder) is the point-mass network unchanged; only the per-waypoint input layer
(position + two rotation columns + tau: 10 channels) and the output layer ((v, omega): 6)
differ. Local-geometry features are not defined for the body here and are refused.
"""
from __future__ import annotations

from typing import Sequence

from torch import nn

from ..models.pointnet import PointNetEncoder
from ..models.sizes import CPU
from ..models.tcn import DilatedTCN
from .frames import POSE_FEATURES, POSE_VELOCITY


class PoseTCN(DilatedTCN):
    def __init__(self, channels: int = 192, n_blocks: int = 8, dilations: Sequence[int] = (1, 2, 4, 8, 16, 32),
                 cond_dim: int = 13, time_dim: int = 128, encoder: PointNetEncoder | None = None,
                 kernel_size: int = 3, groups: int = 8):
        super().__init__(channels, n_blocks, dilations, cond_dim, time_dim, False, encoder, kernel_size, groups)
        self.inp = nn.Conv1d(POSE_FEATURES + 1, channels, 1)
        self.head[-1] = nn.Conv1d(channels, POSE_VELOCITY, 1)


def cpu_pose_network(frame) -> PoseTCN:
    """The CPU-size pose trunk (``models.sizes.CPU``) matching a ``PoseFrame``'s conditioning."""
    kw = {k: v for k, v in CPU.items() if k != "encoder"}
    enc = PointNetEncoder(query_dim=frame.obstacle_query_dim, **CPU["encoder"])
    return PoseTCN(cond_dim=frame.cond_dim, encoder=enc, **kw)

"""The two documented network sizes (exact init args, for the YAML configs).

paper (2,159,703 parameters in the reduced frame, paper Sec. 4.1: 2.16M):
    DilatedTCN(channels=176, n_blocks=8, dilations=(1, 2, 4, 8, 16, 32), time_dim=116,
               encoder=PointNetEncoder(hidden=256, out_dim=128, n_layers=3, query_dim=q),
               cond_dim=c)
cpu (218,947 parameters in the reduced frame; the CPU scale, about 1.1k training samples/s
     fp32 on one loaded core at batch 256):
    DilatedTCN(channels=48, n_blocks=5, dilations=(1, 2, 4, 8, 16, 32), time_dim=64,
               encoder=PointNetEncoder(hidden=128, out_dim=128, n_layers=3, query_dim=q),
               cond_dim=c)
with (c, q) read off the frame: World (6, 0), QueryConditioned (6, 6), Translation (3, 0),
Reduced / FrameAveraging (1, 0). The SO(2) backbone takes the same arguments.
"""
from __future__ import annotations

from torch import nn

from ..frames.base import Frame
from ..frames.reduced import Reduced
from .pointnet import PointNetEncoder
from .tcn import DilatedTCN

PAPER = dict(channels=176, n_blocks=8, dilations=(1, 2, 4, 8, 16, 32), time_dim=116,
             encoder=dict(hidden=256, out_dim=128, n_layers=3))
CPU = dict(channels=48, n_blocks=5, dilations=(1, 2, 4, 8, 16, 32), time_dim=64,
           encoder=dict(hidden=128, out_dim=128, n_layers=3))


def _build(size: dict, frame: Frame | None, local_geometry: bool, equivariant: bool) -> nn.Module:
    frame = Reduced() if frame is None else frame
    kw = {k: v for k, v in size.items() if k != "encoder"}
    if equivariant:
        from .so2 import SO2EquivariantTCN, SO2PointNetEncoder
        enc = SO2PointNetEncoder(**size["encoder"])
        return SO2EquivariantTCN(cond_dim=frame.cond_dim, local_geometry=local_geometry, encoder=enc, **kw)
    enc = PointNetEncoder(query_dim=frame.obstacle_query_dim, **size["encoder"])
    return DilatedTCN(cond_dim=frame.cond_dim, local_geometry=local_geometry, encoder=enc, **kw)


def paper_network(frame: Frame | None = None, local_geometry: bool = False,
                  equivariant: bool = False) -> nn.Module:
    """The paper-size trunk for ``frame`` (default Reduced); ``equivariant`` picks the SO(2) one."""
    return _build(PAPER, frame, local_geometry, equivariant)


def cpu_network(frame: Frame | None = None, local_geometry: bool = False,
                equivariant: bool = False) -> nn.Module:
    """The CPU-size trunk (about 0.22M parameters)."""
    return _build(CPU, frame, local_geometry, equivariant)


def count_parameters(module: nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())

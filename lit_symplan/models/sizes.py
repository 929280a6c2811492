"""The documented network sizes, read from the scale presets that state them.

``configs/scale/paper.yaml`` (the paper's 2.16M parameters in the reduced frame, Sec. 4.1),
``configs/scale/cpu.yaml`` (the CPU reproduction scale) and ``configs/scale/tiny.yaml`` (smoke
runs and the property tests' untrained networks) hold the numbers; ``PAPER`` / ``CPU`` / ``TINY``
are their network init args, and ``paper_network(frame)`` / ``cpu_network(frame)`` /
``tiny_network(frame)`` build them for a frame, reading cond_dim, the encoder's query_dim and
the per-waypoint sizes off it.
The SO(2) backbone takes the same arguments (on the point mass only).
"""
from __future__ import annotations

import yaml
from torch import nn

from ..constants import CONFIG_DIR
from ..frames.base import Frame
from ..frames.reduced import Reduced
from .pointnet import PointNetEncoder
from .tcn import DilatedTCN


def scale_network_size(scale: str) -> dict:
    """The DilatedTCN init args that ``configs/scale/<scale>.yaml`` sets (encoder args nested)."""
    cfg = yaml.safe_load((CONFIG_DIR / "scale" / f"{scale}.yaml").read_text())
    net = dict(cfg["model"]["field"]["init_args"]["network"]["init_args"])
    net["encoder"] = dict(net["encoder"]["init_args"])
    return net


PAPER = scale_network_size("paper")
CPU = scale_network_size("cpu")
TINY = scale_network_size("tiny")


def _build(size: dict, frame: Frame | None, local_geometry: bool, equivariant: bool) -> nn.Module:
    frame = Reduced() if frame is None else frame
    kw = {k: v for k, v in size.items() if k != "encoder"}
    if equivariant:
        from .so2 import SO2EquivariantTCN, SO2PointNetEncoder
        enc = SO2PointNetEncoder(**size["encoder"])
        return SO2EquivariantTCN(cond_dim=frame.cond_dim, local_geometry=local_geometry, encoder=enc, **kw)
    enc = PointNetEncoder(query_dim=frame.obstacle_query_dim, **size["encoder"])
    return DilatedTCN(cond_dim=frame.cond_dim, local_geometry=local_geometry, encoder=enc,
                      state_features=frame.space.feature_dim, velocity_dim=frame.space.tangent_dim,
                      space=frame.space, **kw)


def paper_network(frame: Frame | None = None, local_geometry: bool = False,
                  equivariant: bool = False) -> nn.Module:
    """The paper-size trunk for ``frame`` (default Reduced); ``equivariant`` picks the SO(2) one."""
    return _build(PAPER, frame, local_geometry, equivariant)


def cpu_network(frame: Frame | None = None, local_geometry: bool = False,
                equivariant: bool = False) -> nn.Module:
    """The CPU-size trunk."""
    return _build(CPU, frame, local_geometry, equivariant)


def tiny_network(frame: Frame | None = None, local_geometry: bool = False,
                 equivariant: bool = False) -> nn.Module:
    """The smoke-test trunk (about 9k parameters): what equivariance property tests run on."""
    return _build(TINY, frame, local_geometry, equivariant)


def count_parameters(module: nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())

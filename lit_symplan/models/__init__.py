"""Networks of the learned planner (paper Sec. 4.1) and the world-level field.

``VelocityField(frame, network)`` is what objectives train and sample; a network is either the
plain ``DilatedTCN`` (with a ``PointNetEncoder``) or the roll-equivariant ``SO2EquivariantTCN``
(with an ``SO2PointNetEncoder``), both called as ``net(x_f, t, scene_f, cond) -> v_f``.
``paper_network(frame)`` / ``cpu_network(frame)`` build the two documented sizes (sizes.py).
Activations are SiLU throughout (on this CPU build Mish costs 5x as much for the same role).
"""
from .embeddings import SinusoidalTimeEmbedding, TimeMLP
from .film import FiLM
from .pointnet import PointNetEncoder, obstacle_features, masked_max
from .local_geometry import local_geometry_features
from .tcn import DilatedTCN
from .field import VelocityField

__all__ = ["SinusoidalTimeEmbedding", "TimeMLP", "FiLM", "PointNetEncoder", "obstacle_features",
           "masked_max", "local_geometry_features", "DilatedTCN", "VelocityField"]
from .sizes import PAPER, CPU, paper_network, cpu_network, count_parameters

__all__ += ["PAPER", "CPU", "paper_network", "cpu_network", "count_parameters"]
from .so2_layers import ComplexConv1d, ComplexLinear, RotNorm, SO2FiLM
from .so2_pointnet import SO2PointNetEncoder, so2_obstacle_features
from .so2 import SO2EquivariantTCN

__all__ += ["ComplexConv1d", "ComplexLinear", "RotNorm", "SO2FiLM", "SO2PointNetEncoder",
            "so2_obstacle_features", "SO2EquivariantTCN"]

"""Networks of the learned planner (paper Sec. 4.1) and the world-level field.

``VelocityField(frame, network)`` is what objectives train and sample; a network is either the
plain ``DilatedTCN`` (with a ``PointNetEncoder``) or the roll-equivariant ``SO2EquivariantTCN``
(with an ``SO2PointNetEncoder``) or, in the world frame, the SO(3)-equivariant
``SO3EquivariantTCN`` (with an ``SO3PointNetEncoder``), all called as ``net(x_f, t, scene_f, cond) -> v_f``.
``paper_network(frame)`` / ``cpu_network(frame)`` / ``tiny_network(frame)`` build the documented
sizes (sizes.py); the contract a network keeps is ``base.PlannerNetwork``.
Activations are SiLU throughout (on this CPU build Mish costs 5x as much for the same role).
"""
from .embeddings import SinusoidalTimeEmbedding, TimeMLP
from .field import VelocityField
from .film import FiLM
from .local_geometry import local_geometry_features
from .pointnet import PointNetEncoder, masked_max, obstacle_features
from .sizes import CPU, PAPER, TINY, count_parameters, cpu_network, paper_network, tiny_network
from .so2 import SO2EquivariantTCN
from .so2_layers import ComplexConv1d, ComplexLinear, RotNorm, SO2FiLM
from .so2_pointnet import SO2PointNetEncoder, so2_obstacle_features
from .so3 import SO3EquivariantTCN
from .so3_layers import SO3FiLM, VectorConv1d, VectorLinear, VectorNorm
from .so3_pointnet import SO3PointNetEncoder, so3_obstacle_features
from .tcn import DilatedTCN

__all__ = ["SinusoidalTimeEmbedding", "TimeMLP", "FiLM", "PointNetEncoder", "obstacle_features",
           "masked_max", "local_geometry_features", "DilatedTCN", "VelocityField",
           "PAPER", "CPU", "TINY", "paper_network", "cpu_network", "tiny_network", "count_parameters",
           "ComplexConv1d", "ComplexLinear", "RotNorm", "SO2FiLM", "SO2PointNetEncoder",
           "so2_obstacle_features", "SO2EquivariantTCN", "SO3EquivariantTCN", "SO3PointNetEncoder",
           "so3_obstacle_features", "SO3FiLM", "VectorConv1d", "VectorLinear", "VectorNorm"]

"""Networks of the learned planner: trunk, obstacle encoder, FiLM, time embedding, the world field."""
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

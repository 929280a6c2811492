"""lit_symplan: learned motion planners that know their symmetry.

Implements "What Symmetry Buys a Learned Motion Planner": the PointMass3D benchmark, classical
planners and the expert pipeline, flow-matching / DDPM planners with pluggable frames and
symmetry mechanisms, and the paper's evaluation protocol.
"""
from .geometry.scene import Scene

__version__ = "0.1.0"


def __getattr__(name):
    # Planner pulls in torch models + lightning; import it only when asked for.
    if name == "Planner":
        from .planner import Planner
        return Planner
    raise AttributeError(name)


__all__ = ["Scene", "Planner", "__version__"]

"""lit_symplan: learned motion planners that know their symmetry.

Implements "What Symmetry Buys a Learned Motion Planner": the PointMass3D benchmark, classical
planners and the expert pipeline, flow-matching / DDPM planners with pluggable frames and
symmetry mechanisms, and the paper's evaluation protocol.
"""
from .geometry.scene import Scene

__version__ = "0.1.0"


def shipped_checkpoint(name: str = "best_cpu"):
    """The path of a checkpoint shipped with the package (``checkpoints/<name>.ckpt``), found from
    the package's own location, so it works from any working directory."""
    from pathlib import Path
    root = Path(__file__).resolve().parents[1] / "checkpoints"
    path = root / f"{name}.ckpt"
    if not path.is_file():
        known = sorted(p.stem for p in root.glob("*.ckpt"))
        raise FileNotFoundError(f"no shipped checkpoint {name!r} (shipped: {', '.join(known) or 'none'})")
    return path


def __getattr__(name):
    # Planner pulls in torch models + lightning; import it only when asked for.
    if name == "Planner":
        from .planner import Planner
        return Planner
    raise AttributeError(name)


__all__ = ["Scene", "Planner", "shipped_checkpoint", "__version__"]

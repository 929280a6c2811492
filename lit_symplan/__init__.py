"""lit_symplan: learned motion planners that know their symmetry.

Implements "What Symmetry Buys a Learned Motion Planner": the PointMass3D benchmark, classical
planners and the expert pipeline, flow-matching / DDPM planners with pluggable frames and
symmetry mechanisms, and the paper's evaluation protocol.
"""

__version__ = "0.1.0"

import os as _os  # noqa: E402

# numba's parallel kernels start an OpenMP pool of one thread per core and set the process's
# OpenMP thread count to it, which torch shares: under OMP_NUM_THREADS=1 torch would run (and
# label its device) with every core. A thread count the user gave holds for numba too.
if "OMP_NUM_THREADS" in _os.environ:
    _os.environ.setdefault("NUMBA_NUM_THREADS", _os.environ["OMP_NUM_THREADS"])

from .presets import find_config, shipped_checkpoint  # noqa: E402  (no torch: stdlib only)


def __getattr__(name):
    # Scene and Planner pull in torch (Planner also lightning): import them only when asked for,
    # so `import lit_symplan` and `python -m lit_symplan --help` stay quick.
    if name == "Scene":
        from .geometry.scene import Scene
        return Scene
    if name == "Planner":
        from .planner import Planner
        return Planner
    raise AttributeError(name)


__all__ = ["Scene", "Planner", "find_config", "shipped_checkpoint", "__version__"]

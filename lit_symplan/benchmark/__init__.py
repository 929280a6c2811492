"""The PointMass3D benchmark: deterministic scenes and problem sets."""
from .problems import (
    HELDOUT_SHA256,
    MIN_SEPARATION,
    SAMPLE_BOUND,
    Problem,
    env_problems,
    heldout_problems,
    parse_env_range,
    problems_hash,
    sample_pairs,
    training_pairs,
)
from .scenes import (
    BOX_HALF_EXTENT_RANGE,
    CENTER_BOUND,
    DEFAULT_SEED,
    GENERATOR_VERSION,
    SPHERE_RADIUS_RANGE,
    clutter_counts,
    make_scene,
    make_scenes,
)

__all__ = [n for n in dir() if not n.startswith("_")]

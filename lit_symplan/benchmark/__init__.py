"""The PointMass3D benchmark: deterministic scenes and problem sets."""
from .scenes import (make_scene, make_scenes, clutter_counts, GENERATOR_VERSION, DEFAULT_SEED,
                     SPHERE_RADIUS_RANGE, BOX_HALF_EXTENT_RANGE, CENTER_BOUND)
from .problems import (Problem, heldout_problems, training_pairs, sample_pairs, env_problems, env_problems_pairs,
                       problems_hash, parse_env_range, MIN_SEPARATION, SAMPLE_BOUND, HELDOUT_SHA256)

__all__ = [n for n in dir() if not n.startswith("_")]

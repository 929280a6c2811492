"""Exact geometry: scenes, signed distance, the query frame, SE(3) and dense path checks."""
from .frames import (
    QueryFrame,
    from_frame_points,
    from_frame_vectors,
    query_frame,
    roll,
    scene_from_frame,
    scene_to_frame,
    to_frame_points,
    to_frame_vectors,
    transform_scene,
)
from .resample import collision_free, path_clearance, resample_path, resample_paths_padded
from .scene import SCENE_KEYS, Scene
from .sdf import check_endpoints_free, primitive_distances, sdf, sdf_and_grad
from .se3 import (
    apply_points,
    apply_scene,
    apply_trajectory,
    apply_vectors,
    quat_to_matrix,
    random_rigid_motion,
    random_rotation,
)
from .spaces import ArmJoints, Euclidean3, SE3Poses, StateSpace
from .validate import check_finite, check_query, check_scene, check_trajectory

# Generic names: to_frame / from_frame act on points.
to_frame = to_frame_points
from_frame = from_frame_points

__all__ = [n for n in dir() if not n.startswith("_")]

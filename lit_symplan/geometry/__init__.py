"""Exact geometry: scenes, signed distance, the query frame, SE(3) and dense path checks."""
from .scene import Scene, SCENE_KEYS
from .sdf import sdf, sdf_and_grad, primitive_distances
from .frames import (QueryFrame, query_frame, roll, to_frame_points, from_frame_points,
                     to_frame_vectors, from_frame_vectors, scene_to_frame, scene_from_frame,
                     transform_scene)
from .resample import resample_path, resample_paths_padded, path_clearance, collision_free
from .se3 import (random_rotation, random_rigid_motion, apply_points, apply_vectors, apply_scene,
                  apply_trajectory, quat_to_matrix)
from .spaces import Euclidean3, SE3Poses, StateSpace
from .validate import check_query, check_trajectory, check_scene, check_finite, check_endpoints_free

# Generic names: to_frame / from_frame act on points.
to_frame = to_frame_points
from_frame = from_frame_points

__all__ = [n for n in dir() if not n.startswith("_")]

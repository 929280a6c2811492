"""The second state space: an L-shaped five-sphere rigid body planning in SE(3).

Poses are 7-vectors (x, y, z, qw, qx, qy, qz); trajectories (..., 64, 7) trace geodesic
segments (straight in position, slerp in rotation). Parts, following the package's arrow:
body (sphere offsets) -> so3 / poses (interpolation, the SE(3) metric) -> collision (numba
dense check) -> problems (held-out pose problems) -> ompl_se3 / expert (OMPL SE3 RRT-Connect,
shortcut, resample, refine) -> dataset / generate (shards) -> frames / network / field / flow
(learning on R^3 x SO(3)) -> datamodule / module / train / planner -> evaluate / table.

    python -m lit_symplan.rigid.generate --config configs/data/rigid_cpu.yaml
    python -m lit_symplan.rigid.train fit --config configs/cells/rigid/reduced.yaml --config configs/cells/rigid/scale_cpu.yaml
    python -m lit_symplan.rigid.evaluate --planner geodesic|expert --out DIR
    python -m lit_symplan.rigid.evaluate --ckpt CKPT --out DIR
    python -m lit_symplan.rigid.table --floor DIR --world DIR --reduced DIR
"""
from .body import L_BODY_MAX_OFFSET, L_BODY_OFFSETS, L_BODY_RADIUS, sphere_centers
from .collision import body_clearance, pose_clearance, pose_clearance_multi, pose_free
from .poses import (POSE_DIM, check_poses, densify, geodesic_trajectory, make_pose, normalize_poses,
                    pose_distance, resample_keep_vertices, reverse_trajectory, segment_counts, split_pose)
from .problems import (RigidProblem, rigid_heldout_problems, rigid_training_pairs, sample_free_poses,
                       sample_pose_pairs)

from .expert import RigidExpert
from .frames import PoseFrame, PoseFrameAveraging
from .network import PoseTCN, cpu_pose_network
from .field import PoseVelocityField
from .flow import PoseFlowMatching
from .dataset import load_rigid_shard, write_env

__all__ = [n for n in dir() if not n.startswith("_")]

# Rigid L-body expert data at CPU scale (used by configs/cells/rigid/*_cpu runs).
# The point-mass pipeline (workers, Ray, resume, sha256 manifest) with poses: `space: se3`.
space: se3          # the rigid L body: pose shards (lit_symplan.data.expert_data.PoseData)
seed: 0
splits:
  train: "0-29"
pairs_per_env: 40
runs_per_pair: 2
reversals: true
chunk_pairs: 10
planner:            # RRT-Connect in SE(3): 100,000 iterations, a 10 s safety net
  class_path: lit_symplan.planners.rigid_expert.RigidExpert
  init_args: {refine_iters: 20}
out: data/rigid_cpu

# Rigid L-body expert data at the paper's scale (600 pairs x 30 paths incl. reversals, 250 envs).
# The point-mass pipeline (workers, Ray, resume, sha256 manifest) with poses: `space: se3`.
space: se3          # the rigid L body: pose shards (lit_symplan.data.expert_data.PoseData)
seed: 0
splits:
  train: "0-249"
pairs_per_env: 600
runs_per_pair: 15
reversals: true
chunk_pairs: 25
planner:            # RRT-Connect in SE(3): 100,000 iterations, a 10 s safety net
  class_path: lit_symplan.planners.rigid_expert.RigidExpert
  init_args: {refine_iters: 20}
out: data/rigid_paper

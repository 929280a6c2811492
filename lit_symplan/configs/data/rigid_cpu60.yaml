# Rigid L-body expert data at the point mass's CPU scale of environments: 60 training envs
# (0-59) and 10 validation envs (240-249), 100 pairs x 2 expert runs (+ reversals = 4 paths a
# pair): 24,000 training paths, six times rigid_cpu.yaml. Used by configs/cells/rigid/scale_cpu60.yaml.
space: se3          # the rigid L body: pose shards (lit_symplan.data.expert_data.PoseData)
seed: 0
splits:
  train: "0-59"
  val: "240-249"
pairs_per_env: 100
runs_per_pair: 2
reversals: true
chunk_pairs: 25
planner:            # RRT-Connect in SE(3): 100,000 iterations, a 10 s safety net
  class_path: lit_symplan.planners.rigid_expert.RigidExpert
  init_args: {refine_iters: 20}
out: data/rigid_cpu60

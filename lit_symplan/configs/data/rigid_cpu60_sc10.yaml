# rigid_cpu60.yaml with a straighter expert: ten rounds of OMPL's partial shortcutting instead of
# one (RigidExpert shortcut_rounds). Medians over 4,000 training paths: the rotations turn 1.97x
# the ends' angle (2.46x after one round) and the centre travels 1.26x the straight line (1.42x)
# (`benchmarks/rigid_diagnostics.py --data DIR`; RESULTS.md section 5). 14,000 expert runs in 769 s
# on one process. A negative result: the paths also move onto the obstacles (median clearance
# 0.0069 -> 0.0010) and reduced_local trained on them is 3.4 points worse (RESULTS.md section 5).
# The same envs, pairs, seeds and budget: 60 training envs x 100 pairs x 4 paths =
# 24,000 paths, validation envs 240-249.
space: se3          # the rigid L body: pose shards (lit_symplan.data.expert_data.PoseData)
seed: 0
splits:
  train: "0-59"
  val: "240-249"
pairs_per_env: 100
runs_per_pair: 2
reversals: true
chunk_pairs: 25
planner:            # RRT-Connect in SE(3): 100,000 iterations, a 10 s safety net, 10 shortcut rounds
  class_path: lit_symplan.planners.rigid_expert.RigidExpert
  init_args: {refine_iters: 20, shortcut_rounds: 10}
out: data/rigid_cpu60_sc10

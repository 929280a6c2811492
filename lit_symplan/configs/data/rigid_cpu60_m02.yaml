# rigid_cpu60.yaml with an expert that keeps the body 0.02 from the scene (RigidExpert margin
# 0.02, halved for a pair whose ends are closer; the default is 0.001). The expert's paths graze
# the obstacles (median clearance 0.007 over the training paths; ten shortcut rounds took it to
# 0.001 and the learned planner's free rate down, RESULTS.md section 5), so a learned planner that
# imitates them with any error collides; this preset gives it room: median clearance 0.0212, 15%
# within 0.01 (60% before), paths 1.50x the line (1.42x); 14,000 runs in 1,497 s on one process
# beside a training run, 6 failed (one by the 10 s safety net). The same envs, pairs, seeds and
# budget: 60 training envs x 100 pairs x 4 paths = 24,000 paths, validation envs 240-249.
space: se3          # the rigid L body: pose shards (lit_symplan.data.expert_data.PoseData)
seed: 0
splits:
  train: "0-59"
  val: "240-249"
pairs_per_env: 100
runs_per_pair: 2
reversals: true
chunk_pairs: 25
planner:            # RRT-Connect in SE(3): 100,000 iterations, a 10 s safety net, a 0.02 margin
  class_path: lit_symplan.planners.rigid_expert.RigidExpert
  init_args: {refine_iters: 20, margin: 0.02}
out: data/rigid_cpu60_m02

# rigid_cpu60.yaml with a straighter expert: ten rounds of OMPL's partial shortcutting instead of
# one (RigidExpert shortcut_rounds). After one round the expert's rotations turn 2.1x the ends'
# angle (median, 60 training problems), after ten 1.5x, and the paths are 12% shorter (RESULTS.md
# section 5). The same envs, pairs, seeds and budget: 60 training envs x 100 pairs x 4 paths =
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

# Panda expert data at CPU scale (used by configs/cells/arm/* with scale_cpu.yaml): 30 tabletop
# envs x 40 pairs x 2 runs (+ reversals), about 2,400 expert runs (~0.3 s each on one core).
# The one pipeline (workers, Ray, resume, sha256 manifest) with joint angles: `space: panda`.
space: panda        # the Franka Panda in joint space: arm shards (lit_symplan.data.expert_data.ArmData)
seed: 0
splits:
  train: "0-29"
pairs_per_env: 40
runs_per_pair: 2
reversals: true
chunk_pairs: 10
planner:            # RRT-Connect in the joint box: 30,000 iterations (98.8% of the held-out problems, docs/arm.md), a 10 s safety net
  class_path: lit_symplan.planners.arm_expert.ArmExpert
  init_args: {max_iterations: 30000, timeout: 10.0}
out: data/arm_cpu

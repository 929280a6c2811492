# Panda expert data at 100 tabletop envs (used by configs/cells/arm/scale_cpu100.yaml): arm_cpu.yaml
# (30 envs) overfit its 26 training scenes from about epoch 30 (RESULTS.md section 10), so this
# preset keeps its pairs, runs and expert and has 100 envs: 100 x 40 pairs x 2 runs (+ reversals)
# = 8,000 expert runs (about 0.4 s each on one core), 16,000 paths; envs 0-89 train, 90-99 validate.
space: panda        # the Franka Panda in joint space: arm shards (lit_symplan.data.expert_data.ArmData)
seed: 0
splits:
  train: "0-99"
pairs_per_env: 40
runs_per_pair: 2
reversals: true
chunk_pairs: 10
planner:            # RRT-Connect in the joint box: 30,000 iterations, a 10 s safety net (as arm_cpu)
  class_path: lit_symplan.planners.arm_expert.ArmExpert
  init_args: {max_iterations: 30000, timeout: 10.0}
out: data/arm_cpu100

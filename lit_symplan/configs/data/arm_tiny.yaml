# Panda expert data, tiny: three tabletop envs for tests and smoke runs (configs/cells/arm/scale_tiny.yaml).
# The one pipeline (workers, Ray, resume, sha256 manifest) with joint angles: `space: panda`
# (needs the `arm` extra). The scenes are the arm's tabletop (35 spheres, 6 boxes on the table).
space: panda        # the Franka Panda in joint space: arm shards (lit_symplan.data.expert_data.ArmData)
seed: 0
splits:
  train: "0-2"
pairs_per_env: 3
runs_per_pair: 1
reversals: true
chunk_pairs: 3
planner:            # RRT-Connect in the joint box: 30,000 iterations, a 10 s safety net
  class_path: lit_symplan.planners.arm_expert.ArmExpert
  init_args: {max_iterations: 30000, timeout: 10.0}
out: data/arm_tiny

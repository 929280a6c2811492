# The CPU scaling grid's data (configs/grids/cpu_scaling.yaml): the `cpu` preset's generator,
# seed and per-pair sizes, with training envs 0..124 instead of 0..59. Per-pair seeding makes
# env k's shard the same bytes as data/cpu's env k (the split list only changes which envs are
# made), so the 60-env cell of the grid is the cpu_repro run. 135 envs, ~7.5 min on 2 cores.
seed: 0
splits:
  train: "0-124"
  val: "240-249"
pairs_per_env: 200
runs_per_pair: 5
reversals: true
min_valid_runs: 1
chunk_pairs: 25
planner:
  class_path: lit_symplan.planners.Expert
out: data/cpu_scaling

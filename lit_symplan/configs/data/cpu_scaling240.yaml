# The `cpu` preset's generator, seed and per-pair sizes with training envs 0..239, every env a
# training candidate below the validation envs 240-249 (the held-out problems are envs 250-299):
# the data of configs/grids/frame_decay_local_cpu.yaml. Per-pair seeding makes env k's paths the
# same as data/cpu's and data/cpu_scaling's env k (only the split list, and so the config hash
# stored in each shard, differs), so the first 60 envs train exactly what data/cpu trains.
# 250 envs, about 22 min on 2 idle cores (data/cpu's 70 envs: 366 s).
#   python -m lit_symplan generate --config configs/data/cpu_scaling240.yaml --workers 2
seed: 0
splits:
  train: "0-239"
  val: "240-249"
pairs_per_env: 200
runs_per_pair: 5
reversals: true
min_valid_runs: 1
chunk_pairs: 25
planner:
  class_path: lit_symplan.planners.Expert
out: data/cpu_scaling240

# CPU-scale reproduction: the paper's 60 training envs, 200 pairs, 5 runs per pair
# (+ reversals = 10 paths per pair), and 10 validation envs 240..249: 70,000 expert runs.
seed: 0
splits:
  train: "0-59"
  val: "240-249"
pairs_per_env: 200
runs_per_pair: 5
reversals: true
min_valid_runs: 1
chunk_pairs: 25
planner:
  class_path: lit_symplan.planners.Expert
out: data/cpu

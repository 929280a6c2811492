# The README's main job: 20 training envs + 4 validation envs, 150 pairs, 4 runs per pair
# (+ reversals = 8 paths per pair): 14,400 expert runs, a few minutes on 2 cores.
seed: 0
splits:
  train: "0-19"
  val: "240-243"
pairs_per_env: 150
runs_per_pair: 4
reversals: true
min_valid_runs: 1
chunk_pairs: 25
planner:
  class_path: lit_symplan.planners.Expert
out: data/quickstart

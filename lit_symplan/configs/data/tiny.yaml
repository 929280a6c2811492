# Seconds on one core: the test fixture and smoke runs. 6 envs x 8 pairs x 2 runs (+ reversals
# = 4 paths per pair). Validation envs come from 240..249 (250..299 are the held-out test set).
seed: 0
splits:
  train: "0-3"
  val: "248-249"
pairs_per_env: 8
runs_per_pair: 2
reversals: true
min_valid_runs: 1
chunk_pairs: 4
planner:
  class_path: lit_symplan.planners.Expert
out: data/tiny
workers: 1          # spawning processes costs more than this whole job

# The paper's dataset (Sec. "Setup and Calibration"): 300 environments x 600 start-goal pairs
# x 30 paths per pair including time reversals (15 expert runs, each also stored reversed):
# envs 0..249 for training/validation plus the held-out 250..299 (never trained on; the
# DataModule refuses them). 2.7 million expert runs: use --backend ray on a cluster.
seed: 0
splits:
  train: "0-249"
  heldout: "250-299"
pairs_per_env: 600
runs_per_pair: 15
reversals: true
min_valid_runs: 1
chunk_pairs: 25
planner:
  class_path: lit_symplan.planners.Expert
out: data/paper

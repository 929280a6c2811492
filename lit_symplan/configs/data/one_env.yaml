# The fitting ladder's first rung (RESULTS.md "Why it underfits"): one training environment
# (env 0) at the paper's density, 600 pairs x (15 expert runs + their reversals) = 18,000
# paths, and env 1 likewise so a 2-env rung needs no second dataset; env 240 validates.
seed: 0
splits: {train: "0-1", val: "240-240"}
pairs_per_env: 600
runs_per_pair: 15
reversals: true
min_valid_runs: 1
chunk_pairs: 50
planner: {class_path: lit_symplan.planners.Expert}
out: data/one_env

# The paper's density on its smallest scaling cell: 20 training environments x 600 pairs x
# (15 expert runs + their reversals) = 360,000 paths, and 2 validation environments. Per-pair
# seeding makes env 0 array-identical to data/one_env's, so envs 0..4 are the fitting
# ladder's 5-environment rung (--data.train_envs=5) and all 20 its third rung.
seed: 0
splits: {train: "0-19", val: "240-240"}
pairs_per_env: 600
runs_per_pair: 15
reversals: true
min_valid_runs: 1
chunk_pairs: 50
planner: {class_path: lit_symplan.planners.Expert}
out: data/density20

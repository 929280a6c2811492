# The `cpu` data with few directions: the same environments, pairs per env, runs and reversals,
# but every start-goal pair of an environment lies along one axis of its own (benchmark.directions;
# with reversals, both ways along it): the query directions that give the reduced frame its
# implicit roll diversity are gone. Tested on the ordinary held-out problems.
seed: 0
splits:
  train: "0-59"
  val: "240-249"
pairs_per_env: 200
runs_per_pair: 5
reversals: true
directions: 1
min_valid_runs: 1
chunk_pairs: 25
planner:
  class_path: lit_symplan.planners.Expert
out: data/cpu_one_direction

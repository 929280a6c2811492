# The shipped checkpoints and the levels measured for them (RESULTS.md), read by
# `python -m lit_symplan checkpoints` and docs/checkpoints.md. One place for these numbers:
# the docs name a checkpoint and point here rather than repeat its level.
#
# protocol: the point mass's 500 held-out problems (environments 250-299 x 10 pairs, 40 obstacles),
#           20 samples per query at temperature 1, the checkpoint's own step count; AMD EPYC CPU, fp32.
#           An entry with `protocol: NAME` is measured on protocols.NAME instead, against its floor.
# role:     planner (use it), baseline (the world frame beside its reduced pair), record (kept to
#           reproduce old rows; below the floor). Above / below the floor is derived from `free`.
floor: {planner: straight line, free: 16.20, source: "RESULTS.md section 1"}
protocols:
  arm:
    what: "the Franka arm's 500 held-out problems (environments 250-299 x 10 pairs), 20 samples at temperature 1, 8 steps, unguided; AMD EPYC CPU, fp32"
    floor: {planner: straight joint-space interpolation, free: 15.40, source: "RESULTS.md section 13"}
  rigid:
    what: "the rigid L body's 500 held-out problems in SE(3) (environments 250-299 x 10 pairs), 20 samples at temperature 1, 8 steps, unguided; AMD EPYC CPU, fp32"
    floor: {planner: geodesic interpolation, free: 5.00, source: "RESULTS.md section 5"}
checkpoints:
  best_cpu:
    cell: reduced_local
    role: planner
    what: the shipped planner (reduced frame + local geometry, bridge prior, 30 epochs)
    free: 55.61
    best_of_20: 91.80
    source: RESULTS.md section 3, docs/experiments/shipped_planner.md
  fast_cpu:
    cell: reduced_local
    role: planner
    what: a 2-step reflow student of best_cpu, the fast hybrid's learned stage (2 steps)
    free: 42.70
    best_of_20: 78.40
    source: RESULTS.md section 9.1
  reduced_recipe_cpu:
    cell: reduced
    role: planner
    what: the recipe's reduced frame, global geometry only (8 epochs, 60 environments, seed 0)
    free: 25.57
    best_of_20: 58.20
    source: RESULTS.md section 2.1, docs/experiments/headline_pair.md
  world_recipe_cpu:
    cell: world
    role: baseline
    what: the recipe's world frame, the baseline of reduced_recipe_cpu (the paper's world model is below the floor too)
    free: 11.12
    best_of_20: 40.00
    source: RESULTS.md section 2.1, docs/experiments/headline_pair.md
  world_equivariant_local_cpu:
    cell: world_equivariant_local
    role: planner
    what: "the world frame with the SO(3)-equivariant backbone + local geometry (8 epochs, 60 environments, seed 0): the best model of the frame x architecture grid, exactly equivariant"
    free: 54.04
    best_of_20: 92.40
    source: RESULTS.md section 12.2
  world_equivariant_cpu:
    cell: world_equivariant
    role: planner
    what: "the world frame with the SO(3)-equivariant backbone, global geometry only (8 epochs, 60 environments, seed 0): above the reduced frame at the same budget"
    free: 32.54
    best_of_20: 66.20
    source: RESULTS.md section 12.2
  reduced_cpu:
    cell: reduced
    role: record
    what: the white-prior run's model (4 epochs), underfit; kept to reproduce that run's rows
    free: 11.49
    best_of_20: 45.20
    source: RESULTS.md section 3, docs/experiments/white_prior_cpu_repro.md
  world_cpu:
    cell: world
    role: record
    what: the white-prior run's model (4 epochs), underfit; kept to reproduce that run's rows
    free: 9.07
    best_of_20: 43.40
    source: RESULTS.md section 3, docs/experiments/white_prior_cpu_repro.md
  arm_base_yaw_local_cpu:
    protocol: arm
    cell: arm_base_yaw_local
    role: record
    what: "the Franka arm in joint space (base yaw frame + local geometry, 26 scenes, epoch 21 of 30, the regenerated problem set), below its floor unguided; with guidance, RESULTS.md section 13"
    free: 8.88
    best_of_20: 31.60
    source: RESULTS.md section 13, "The arm on the regenerated problem set"
  rigid_reduced_local_cpu:
    protocol: rigid
    cell: rigid_reduced_local
    role: planner
    what: "the rigid L body in SE(3) (reduced frame + local geometry, rot_weight 0.1, 60 scenes, epoch 31 of 40, seed 0); with guidance w 1: 72.65 free, 99.60 best-of-20"
    free: 11.98
    best_of_20: 47.00
    source: RESULTS.md section 13, "The rigid body with guidance"

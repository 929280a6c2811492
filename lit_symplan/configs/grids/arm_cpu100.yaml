# The Panda's learned cells on 90 training scenes (configs/data/arm_cpu100.yaml: 90 envs x 40 pairs
# x 4 paths, 14,340 valid joint paths as generated, validation envs 90-99), the recipe (bridge prior,
# lr 3e-3), 40 epochs = 4,480 steps (112 an epoch) at batch 128, the local-geometry pair first, seeds
# matched across cells.
# One knob against configs/grids/arm_cpu.yaml: the number of training scenes (26 there, 90 here).
#   python -m lit_symplan generate --config configs/data/arm_cpu100.yaml
#   python -m lit_symplan sweep --grid configs/grids/arm_cpu100.yaml --parallel 2
# no-floors: the untrained-prior floor dense-checks 5 x 10,000 jittery joint paths (over 20 minutes
# on one core; the arm's check subdivides by sphere motion); the straight floor of the same 500
# problems is `evaluate --domain arm --planner straight`.
name: arm_cpu100
out: runs/arm_cpu100
scale: configs/cells/arm/scale_cpu100.yaml
cells: [arm/base_yaw_local, arm/world_local, arm/base_yaw, arm/world]
seeds: [0, 1]
threads_per_run: 1
checkpoint: best
fit_args:
  - --config=configs/recipe/cpu.yaml
  - --trainer.max_epochs=40
  - --data.num_workers=0
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8, no-residual: true, no-floors: true}

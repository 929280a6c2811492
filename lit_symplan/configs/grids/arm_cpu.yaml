# The Panda's learned cells at CPU scale: the arm_cpu preset (26 training envs x 40 pairs x 4
# paths = 4,160 joint paths, validation envs 26-29), the adopted recipe (bridge prior, lr 3e-3),
# 150 epochs = 4,800 steps at batch 128, the local-geometry pair first, seeds matched across cells.
#   python -m lit_symplan generate --config configs/data/arm_cpu.yaml
#   python -m lit_symplan sweep --grid configs/grids/arm_cpu.yaml --parallel 2
# no-floors: the untrained-prior floor dense-checks 5 x 10,000 jittery joint paths (over 20 minutes
# on one core; the arm's check subdivides by sphere motion); the straight floor of the same 500
# problems is `evaluate --domain arm --planner straight`.
name: arm_cpu
out: runs/arm_cpu
scale: configs/cells/arm/scale_cpu.yaml
cells: [arm/base_yaw_local, arm/world_local, arm/base_yaw, arm/world]
seeds: [0, 1]
threads_per_run: 1
checkpoint: best
fit_args:
  - --config=configs/recipe/cpu.yaml
  - --trainer.max_epochs=150
  - --data.num_workers=0
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8, no-residual: true, no-floors: true}

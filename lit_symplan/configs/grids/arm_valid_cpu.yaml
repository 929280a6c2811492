# The Panda's learned cell on the regenerated problem set (this version's check: the refitted sphere
# cover and the exact link 5 / wrist table), on the arm_cpu data (26 training envs x 40 pairs x 4 paths,
# validation envs 26-29), the recipe (bridge prior, lr 3e-3), the best-validation checkpoint of 30 epochs
# at batch 128 (the previous set's run was best at epoch 19 and overfitted after it), two seeds.
#   python -m lit_symplan generate --config configs/data/arm_cpu.yaml --workers 2
#   python -m lit_symplan sweep --grid configs/grids/arm_valid_cpu.yaml --parallel 2
# Each run is evaluated unguided and with guidance (w 1, 48 final steps: the arm's best single setting).
name: arm_valid_cpu
out: runs/arm_valid_cpu
scale: configs/cells/arm/scale_cpu.yaml
cells: [arm/base_yaw_local]
seeds: [0, 1]
threads_per_run: 1
checkpoint: best
fit_args:
  - --config=configs/recipe/cpu.yaml
  - --trainer.max_epochs=30
  - --data.num_workers=0
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8, no-residual: true, no-floors: true}
extra_evaluations:
  guided: {guidance-weight: 1, guidance-final-steps: 48}

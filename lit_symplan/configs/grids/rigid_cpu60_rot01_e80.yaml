# The global-only pair of rigid_cpu60_rot01.yaml at twice the epochs (80 = 14,960 steps): at 40 the
# reduced model's validation loss was still falling at the last epoch on both seeds (best = last)
# while the world model's had turned up at epoch 12-14. One knob: the budget (its learning-rate
# schedule follows max_epochs). Reduced first.
#   python -m lit_symplan sweep --grid configs/grids/rigid_cpu60_rot01_e80.yaml --parallel 2
name: rigid_cpu60_rot01_e80
out: runs/rigid_cpu60_rot01_e80
scale: configs/cells/rigid/scale_cpu60.yaml
cells: [rigid/reduced, rigid/world]
seeds: [0, 1]
threads_per_run: 1
checkpoint: best
fit_args:
  - --config=configs/recipe/cpu.yaml
  - --trainer.max_epochs=80
  - --model.objective.init_args.rot_weight=0.1
  - --data.num_workers=0
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8, no-residual: true}

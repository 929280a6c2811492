# rigid_cpu60.yaml with the rotation's share of the flow-matching loss cut tenfold (rot_weight 0.1):
# 88% of the loss was the expert's wandering rotations, fitted at the translation's expense
# (RESULTS.md section 5). The same data, seeds, schedule and protocol; only that knob differs.
# As there: the rigid_cpu60 preset (60
# training envs x 100 pairs x 4 paths = 24,000 paths, validation envs 240-249), the adopted recipe
# (bridge prior on the six tangent coordinates, lr 3e-3), 40 epochs = 7,480 steps at batch 128 (the
# point mass's 8-epoch recipe budget), local-geometry pair first, seeds matched across cells.
#   python -m lit_symplan generate --config configs/data/rigid_cpu60.yaml
#   python -m lit_symplan sweep --grid configs/grids/rigid_cpu60_rot01.yaml --parallel 2
name: rigid_cpu60_rot01
out: runs/rigid_cpu60_rotw01
scale: configs/cells/rigid/scale_cpu60.yaml
cells: [rigid/reduced_local, rigid/world_local, rigid/reduced, rigid/world]
seeds: [0, 1]
threads_per_run: 1
checkpoint: best
fit_args:
  - --config=configs/recipe/cpu.yaml
  - --trainer.max_epochs=40
  - --model.objective.init_args.rot_weight=0.1
  - --data.num_workers=0
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8, no-residual: true}

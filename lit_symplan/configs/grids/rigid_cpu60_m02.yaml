# rigid_cpu60_rot01.yaml on data from an expert that keeps a 0.02 margin (configs/data/rigid_cpu60_m02.yaml;
# the default expert's paths graze the obstacles). The same rot_weight 0.1, seeds, schedule and
# protocol; only the training data's expert differs.
#   python -m lit_symplan generate --config configs/data/rigid_cpu60_m02.yaml
#   python -m lit_symplan sweep --grid configs/grids/rigid_cpu60_m02.yaml --parallel 2
name: rigid_cpu60_m02
out: runs/rigid_cpu60_m02
scale: configs/cells/rigid/scale_cpu60.yaml
cells: [rigid/reduced_local, rigid/world_local, rigid/reduced, rigid/world]
seeds: [0, 1]
threads_per_run: 1
checkpoint: best
fit_args:
  - --config=configs/recipe/cpu.yaml
  - --trainer.max_epochs=40
  - --model.objective.init_args.rot_weight=0.1
  - --data.root=data/rigid_cpu60_m02
  - --data.num_workers=0
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8, no-residual: true}

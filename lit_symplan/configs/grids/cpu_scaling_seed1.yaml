# A second seed of the scaling grid's cells (configs/grids/cpu_scaling.yaml; the cheapest
# point, 20 envs, had the largest one-seed gap, 125 the smallest).
# Run: python -m lit_symplan sweep --grid configs/grids/cpu_scaling_seed1.yaml --parallel 2
name: cpu_scaling_seed1
out: runs/cpu_scaling
scale: configs/scale/cpu.yaml
cells: [world, reduced]
seeds: [1]
threads_per_run: 1
fit_args:
  - --data.root=data/cpu_scaling
  - --trainer.max_epochs=4
  - --data.batch_size=256
  - --data.num_workers=0
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
vary:
  train_envs: {arg: --data.train_envs, values: [20, 125]}
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8}

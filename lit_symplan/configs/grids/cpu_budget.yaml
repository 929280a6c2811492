# The headline pair against the training budget at CPU scale: 1 and 2 epochs (each with its own
# warm-up + cosine schedule), beside cpu_repro's 4 and cpu_long's 20. Same data and network.
# Run: python -m lit_symplan sweep --grid configs/grids/cpu_budget.yaml --parallel 2
name: cpu_budget
out: runs/cpu_budget
scale: configs/scale/cpu.yaml
cells: [world, reduced]
seeds: [0]
threads_per_run: 1
fit_args:
  - --data.batch_size=256
  - --data.num_workers=0
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
vary:
  epochs: {arg: --trainer.max_epochs, values: [1, 2]}
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8, tag: "train_envs=60"}

# The headline pair with a smaller network: cpu_repro's budget (60 envs, 4 epochs) with 32
# channels in the temporal trunk instead of 64 (the PointNet encoder unchanged).
# Run: python -m lit_symplan sweep --grid configs/grids/cpu_small_model.yaml --parallel 2
name: cpu_small_model
out: runs/cpu_small_model
scale: configs/scale/cpu.yaml
cells: [world, reduced]
seeds: [0]
threads_per_run: 1
fit_args:
  - --trainer.max_epochs=4
  - --data.batch_size=256
  - --data.num_workers=0
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
vary:
  channels: {arg: --model.field.init_args.network.init_args.channels, values: [32]}
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8, tag: "train_envs=60"}

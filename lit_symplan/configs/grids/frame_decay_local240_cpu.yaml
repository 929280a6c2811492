# The 240-environment point of configs/grids/frame_decay_local_cpu.yaml (read its header), seed 0
# (seed 1 with --seeds 2): an epoch of 240 envs is 3,748 steps, so its 7,496 steps are two epochs.
#   python -m lit_symplan generate --config configs/data/cpu_scaling240.yaml --workers 2
#   python -m lit_symplan sweep --grid configs/grids/frame_decay_local240_cpu.yaml --parallel 2   # resumable
name: frame_decay_local240_cpu
out: runs/frame_decay_local240_cpu
scale: configs/scale/cpu.yaml
cells: [world_local, reduced_local]
seeds: [0]
threads_per_run: 1
checkpoint: last
fit_args:
  - --config=configs/recipe/cpu.yaml
  - --data.root=data/cpu_scaling240
  - --trainer.max_epochs=-1
  - --trainer.max_steps=7496
  - --data.batch_size=128
  - --data.num_workers=0
  - --model.compile=true
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
vary:
  train_envs: {arg: --data.train_envs, values: [240]}
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8}

# Where the frame's value beside local geometry stops falling (the paper: +22.4 points at 60
# environments, +17.2 at 250, "we have not found where that decay stops"): reduced_local against
# world_local at 20 and 125 training environments (240: frame_decay_local240_cpu.yaml, seed 0)
# on a MATCHED number of optimiser steps,
# the 7,496 of the 60-environment runs (8 epochs of 60 envs at batch 128), so the number of
# environments is the only thing that varies (fewer environments = more epochs of them). The
# 60-environment point is configs/grids/equivariant_cpu.yaml's world_local / reduced_local (the
# same paths: data/cpu's env k is data/cpu_scaling240's env k). 240 is the most this layout
# allows (training envs lie below the validation envs 240-249 and the held-out 250-299). The
# last checkpoint is evaluated: the budget, not the validation loss, ends a run.
#   python -m lit_symplan generate --config configs/data/cpu_scaling240.yaml --workers 2
#   python -m lit_symplan sweep --grid configs/grids/frame_decay_local_cpu.yaml --parallel 2   # resumable
name: frame_decay_local_cpu
out: runs/frame_decay_local_cpu
scale: configs/scale/cpu.yaml
cells: [world_local, reduced_local]
seeds: [0, 1]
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
  train_envs: {arg: --data.train_envs, values: [20, 125]}
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8}

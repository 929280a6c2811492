# The gap against the training budget, with models that learn (the adopted recipe): world vs
# reduced at 2, 4, 8 and 16 epochs on the 60 training environments of configs/data/cpu.yaml, two
# seeds, each run with its own warm-up + cosine schedule, eager (no torch.compile). Its 8-epoch
# seed-0 pair is the configuration of the shipped checkpoints/{world,reduced}_recipe_cpu.ckpt
# (RESULTS.md 2.3 evaluates those); the 8-epoch 60-environment point is also the 60-environment
# point of configs/grids/recipe_scaling.yaml.
#   python -m lit_symplan sweep --grid configs/grids/recipe_epochs.yaml --parallel 2
name: recipe_epochs
out: runs/recipe_epochs
scale: configs/scale/cpu.yaml
cells: [world, reduced]
seeds: [0, 1]
threads_per_run: 1
checkpoint: last
fit_args:
  - --config=configs/recipe/cpu.yaml
  - --data.batch_size=128
  - --data.num_workers=0
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
vary:
  epochs: {arg: --trainer.max_epochs, values: [2, 4, 8, 16]}
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8, tag: "train_envs=60"}

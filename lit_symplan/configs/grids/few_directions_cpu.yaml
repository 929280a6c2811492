# Few directions per environment: the reduced frame's cells trained on data whose start-goal
# pairs in each environment lie along one axis (configs/data/cpu_one_direction.yaml), at
# recipe_cpu's budget, and tested on the ordinary held-out problems. Does the sixth degree of
# freedom (the roll about the start-goal axis) now need treatment?
#   python -m lit_symplan generate --config configs/data/cpu_one_direction.yaml --workers 2
#   python -m lit_symplan sweep --grid configs/grids/few_directions_cpu.yaml --parallel 2
name: few_directions_cpu
out: runs/few_directions_cpu
scale: configs/scale/cpu.yaml
cells: [reduced, reduced_roll_aug, reduced_so2]
seeds: [0, 1]
threads_per_run: 1
checkpoint: last
fit_args:
  - --config=configs/recipe/cpu.yaml
  - --data.root=data/cpu_one_direction
  - --trainer.max_epochs=8
  - --data.batch_size=128
  - --data.num_workers=0
  - --model.compile=true
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
  - --trainer.callbacks+=lit_symplan.eval.callbacks.HeldoutFreeRate
  - --trainer.callbacks.every_n_epochs=1
  - --trainer.callbacks+=lit_symplan.eval.callbacks.EpochsToLevel
  - --trainer.callbacks.levels=[10,20,30,40,50]
cell_args:      # torch.compile is wired for the DilatedTCN trunk only; the SO(2) trunk runs eager
  reduced_so2: [--model.compile=false]
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8}

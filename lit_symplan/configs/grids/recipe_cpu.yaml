# Every cell of the CPU-scale reproduction retrained with the adopted recipe (bridge prior,
# lr 3e-3, precision auto; configs/recipe/cpu.yaml) at one fixed budget: the `cpu` data preset
# (60 training envs x 200 pairs x 10 paths), 8 epochs (7,496 steps at batch 128, the budget of the
# shipped recipe pair), two seeds matched across cells, one thread a run, two runs at a time.
# The two-by-two comes first so that an interrupted sweep has the orderings it tests.
#   python -m lit_symplan generate --config configs/data/cpu.yaml --workers 2
#   python -m lit_symplan sweep --grid configs/grids/recipe_cpu.yaml --parallel 2
# (reduced + frame averaging is the reduced checkpoint at inference: evaluate --frame-averaging 8)
name: recipe_cpu
out: runs/recipe_cpu
scale: configs/scale/cpu.yaml
cells: [world, reduced, world_local, reduced_local, query_conditioned, translation, reduced_so2,
        world_se3_aug, reduced_roll_aug, world_ddpm, reduced_ddpm]
seeds: [0, 1]
threads_per_run: 1
checkpoint: last
fit_args:
  - --config=configs/recipe/cpu.yaml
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

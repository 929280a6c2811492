# Seed 1 of the world and reduced cells as the shipped pair was trained (seed 0 is that pair,
# checkpoints/world_recipe_cpu.ckpt and reduced_recipe_cpu.ckpt: recipe_cpu's data, recipe and
# 8 epochs, without torch.compile), so that every contrast of the frame x architecture grid has
# both seeds' evaluation files on the same problems.
#   python -m lit_symplan generate --config configs/data/cpu.yaml --workers 2
#   python -m lit_symplan sweep --grid configs/grids/equivariant_base_seed1_cpu.yaml --parallel 2   # resumable
name: equivariant_base_seed1_cpu
out: runs/equivariant_base_seed1_cpu
scale: configs/scale/cpu.yaml
cells: [world, reduced]
seeds: [1]
threads_per_run: 1
checkpoint: last
fit_args:
  - --config=configs/recipe/cpu.yaml
  - --trainer.max_epochs=8
  - --data.batch_size=128
  - --data.num_workers=0
  - --model.compile=false
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
  - --trainer.callbacks+=lit_symplan.eval.callbacks.HeldoutFreeRate
  - --trainer.callbacks.every_n_epochs=1
  - --trainer.callbacks+=lit_symplan.eval.callbacks.EpochsToLevel
  - --trainer.callbacks.levels=[10,20,30,40,50]
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8}

# The ordinary-data side of question 4's difference-in-differences: reduced_roll_aug on the ordinary
# `cpu` data, trained as the plain reduced pair of the frame x architecture grid was (recipe_cpu's
# data, recipe and 8 epochs, eager: checkpoints/reduced_recipe_cpu.ckpt and
# equivariant_base_seed1_cpu), so that `report` asks on the same held-out problems whether roll
# augmentation is worth more with one direction per environment (few_directions_cpu) than with every
# direction. The SO(2) row's ordinary side is equivariant_base_cpu's reduced_so2 against that pair.
#   python -m lit_symplan generate --config configs/data/cpu.yaml --workers 2
#   python -m lit_symplan sweep --grid configs/grids/few_directions_ordinary_cpu.yaml --parallel 2
name: few_directions_ordinary_cpu
out: runs/few_directions_ordinary_cpu
scale: configs/scale/cpu.yaml
cells: [reduced_roll_aug]
seeds: [0, 1]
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

# The gap against the number of training environments, with models that learn (the adopted
# recipe of configs/recipe/cpu.yaml): world vs reduced at 20 and 125 training environments, two
# seeds, the same fixed 8-epoch budget as configs/grids/recipe_cpu.yaml (whose runs are the
# 60-environment point), so fewer environments mean fewer steps, as in the paper's fixed-epoch
# grid. Data first (125 training envs of the cpu scene distribution; envs 0-59 are those of
# configs/data/cpu.yaml's generator and seed):
#   python -m lit_symplan generate --config configs/data/cpu_scaling.yaml
#   python -m lit_symplan sweep --grid configs/grids/recipe_scaling.yaml --parallel 2
name: recipe_scaling
out: runs/recipe_scaling
scale: configs/scale/cpu.yaml
cells: [world, reduced]
seeds: [0, 1]
threads_per_run: 1
checkpoint: last
fit_args:
  - --config=configs/recipe/cpu.yaml
  - --data.root=data/cpu_scaling
  - --trainer.max_epochs=8
  - --data.batch_size=128
  - --data.num_workers=0
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
vary:
  train_envs: {arg: --data.train_envs, values: [20, 125]}
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8}

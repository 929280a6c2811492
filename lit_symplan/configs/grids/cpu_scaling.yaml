# The scaling grid at CPU scale (paper Sec. "Scaling", Fig. 2a): world vs reduced against the
# number of training environments at a fixed epoch budget, so representation is the only thing
# varying (fewer environments = fewer steps, as in the paper's fixed-epoch grid). The 60-env
# point is runs/cpu_repro (same data bytes, same budget). Data first:
#   python -m lit_symplan generate --config configs/data/cpu_scaling.yaml
# then: python -m lit_symplan sweep --grid configs/grids/cpu_scaling.yaml --parallel 2
name: cpu_scaling
out: runs/cpu_scaling
scale: configs/scale/cpu.yaml
cells: [world, reduced]
seeds: [0]
threads_per_run: 1
fit_args:
  - --data.root=data/cpu_scaling
  - --trainer.max_epochs=4
  - --data.batch_size=256
  - --data.num_workers=0
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
vary:
  train_envs: {arg: --data.train_envs, values: [20, 125]}
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8}

# A third seed of the headline pair of cpu_repro (same budget, data, network), for the
# across-seed spread and the seed-matched difference. Results go beside cpu_repro's.
# Run: python -m lit_symplan sweep --grid configs/grids/cpu_repro_seed2.yaml --parallel 2
name: cpu_repro_seed2
out: runs/cpu_repro
scale: configs/scale/cpu.yaml
cells: [world, reduced]
seeds: [2]
threads_per_run: 1
fit_args:
  - --trainer.max_epochs=4
  - --data.batch_size=256
  - --data.num_workers=0
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
  - --trainer.callbacks+=lit_symplan.eval.callbacks.HeldoutFreeRate
  - --trainer.callbacks.every_n_epochs=1
  - --trainer.callbacks+=lit_symplan.eval.callbacks.EpochsToLevel
  - --trainer.callbacks.levels=[5,10,15,20,25,30]
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8, tag: "train_envs=60"}

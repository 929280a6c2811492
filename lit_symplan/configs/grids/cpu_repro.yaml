# The CPU-scale reproduction (RESULTS.md): every paper cell at one fixed budget on the `cpu`
# data preset (60 training envs x 200 pairs x 10 paths), one seed, 1 thread per run, two runs
# at a time on the 2-core machine. Run: python -m lit_symplan sweep --grid configs/grids/cpu_repro.yaml --parallel 2
name: cpu_repro
out: runs/cpu_repro
scale: configs/scale/cpu.yaml
cells: [world, reduced, query_conditioned, world_local, reduced_local, reduced_so2,
        world_ddpm, reduced_ddpm, translation, reduced_roll_aug, world_se3_aug]
# (reduced_fa is evaluated on the reduced checkpoint: evaluate --frame-averaging 8)
seeds: [0]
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

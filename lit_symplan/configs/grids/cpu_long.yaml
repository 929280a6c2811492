# The headline pair (world vs reduced) at a 5x longer budget (20 epochs, the paper's scaling-grid epoch count) than cpu_repro, same data and
# network: does the frame's gap grow with optimisation, as the paper's 20-epoch vs converged
# numbers say? Run: python -m lit_symplan sweep --grid configs/grids/cpu_long.yaml --parallel 2
name: cpu_long
out: runs/cpu_long
scale: configs/scale/cpu.yaml
cells: [world, reduced]
seeds: [0]
threads_per_run: 1
fit_args:
  - --trainer.max_epochs=20
  - --data.batch_size=256
  - --data.num_workers=0
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
  - --trainer.callbacks+=lit_symplan.eval.callbacks.HeldoutFreeRate
  - --trainer.callbacks.every_n_epochs=1
  - --trainer.callbacks+=lit_symplan.eval.callbacks.EpochsToLevel
  - --trainer.callbacks.levels=[5,10,15,20,25,30]
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8, tag: "train_envs=60"}
# The same models on unseen start-goal pairs in their own training environments 0..49 (the
# held-out problem stream, seen scenes): how much of the held-out failure is about new scenes.
extra_evaluations:
  seen_envs: {envs: "0-49", seen-envs: true, no-residual: true, tag: "scenes=seen"}

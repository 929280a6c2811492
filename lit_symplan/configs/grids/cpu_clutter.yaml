# Learned models on freshly generated layouts at densities they were not trained on (paper
# Sec. "Replications", clutter 8/16/24): the cpu_repro world and reduced seed-0 runs, each
# evaluated three more times with `evaluate --clutter N` (written to <run>/eval_clutter<N>/).
# The fits are cpu_repro's (a finished fit is reused); to evaluate the shipped checkpoints
# without the runs directory: evaluate --ckpt checkpoints/<cell>_cpu.ckpt --clutter N.
# Run: python -m lit_symplan sweep --grid configs/grids/cpu_clutter.yaml --parallel 2
name: cpu_clutter
out: runs/cpu_repro
scale: configs/scale/cpu.yaml
cells: [world, reduced]
seeds: [0]
threads_per_run: 1
fit_args:
  - --trainer.max_epochs=4
  - --data.batch_size=256
  - --data.num_workers=0
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8, tag: "train_envs=60"}
extra_evaluations:
  clutter8: {clutter: 8, no-residual: true}
  clutter16: {clutter: 16, no-residual: true}
  clutter24: {clutter: 24, no-residual: true}
  seen_envs: {envs: "0-49", seen-envs: true, no-residual: true, tag: "scenes=seen"}   # unseen pairs, training scenes

# A second seed of the cells behind the orderings that one seed left in doubt: query
# conditioning alone (about a point in the paper) and local geometry with and without the frame
# (sub-additive in the paper). Same budget as cpu_repro; results go beside its seed 0.
# Run: python -m lit_symplan sweep --grid configs/grids/cpu_repro_seed1_cells.yaml --parallel 2
name: cpu_repro_seed1_cells
out: runs/cpu_repro
scale: configs/scale/cpu.yaml
cells: [reduced_local, world_local, query_conditioned]
seeds: [1]
threads_per_run: 1
fit_args:
  - --trainer.max_epochs=4
  - --data.batch_size=256
  - --data.num_workers=0
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8, tag: "train_envs=60"}

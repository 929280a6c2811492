# The frame x architecture grid at the CPU budget of recipe_cpu (the same recipe, data, steps and
# evaluation): the world-frame SO(3) backbone with and without local geometry, and the cells
# with local geometry that the two-by-two's checkout no longer holds. world, reduced and
# reduced_so2 are recipe_cpu's (seed 0 of world / reduced: the shipped recipe pair).
#   python -m lit_symplan generate --config configs/data/cpu.yaml --workers 2
#   python -m lit_symplan sweep --grid configs/grids/equivariant_cpu.yaml --parallel 2   # resumable
name: equivariant_cpu
out: runs/equivariant_cpu
scale: configs/scale/cpu.yaml
cells: [world_equivariant, world_equivariant_local, world_local, reduced_local, reduced_so2_local]
seeds: [0, 1]
threads_per_run: 1
checkpoint: last
fit_args:
  - --config=configs/recipe/cpu.yaml
  - --trainer.max_epochs=8
  - --data.batch_size=128
  - --data.num_workers=0
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
  - --trainer.callbacks+=lit_symplan.eval.callbacks.HeldoutFreeRate
  - --trainer.callbacks.every_n_epochs=1
  - --trainer.callbacks+=lit_symplan.eval.callbacks.EpochsToLevel
  - --trainer.callbacks.levels=[10,20,30,40,50]
cell_args:      # torch.compile is wired for the DilatedTCN trunk only; the equivariant trunks run eager
  world_local: [--model.compile=true]
  reduced_local: [--model.compile=true]
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8}

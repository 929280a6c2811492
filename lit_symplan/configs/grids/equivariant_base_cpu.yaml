# The three cells of the frame x architecture grid without local geometry that
# configs/grids/equivariant_cpu.yaml does not train (world, reduced, reduced + SO(2) backbone),
# with recipe_cpu's arguments exactly (configs/grids/recipe_cpu.yaml: same data, recipe, 8 epochs,
# compile), so that every contrast of the grid has both seeds' evaluation files on the same
# problems for the paired bootstrap. reduced_so2 first: it is the cell question 2 needs.
#   python -m lit_symplan generate --config configs/data/cpu.yaml --workers 2
#   python -m lit_symplan sweep --grid configs/grids/equivariant_base_cpu.yaml --parallel 2   # resumable
name: equivariant_base_cpu
out: runs/equivariant_base_cpu
scale: configs/scale/cpu.yaml
cells: [reduced_so2, world, reduced]
seeds: [0, 1]
threads_per_run: 1
checkpoint: last
fit_args:
  - --config=configs/recipe/cpu.yaml
  - --trainer.max_epochs=8
  - --data.batch_size=128
  - --data.num_workers=0
  - --model.compile=true
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
  - --trainer.callbacks+=lit_symplan.eval.callbacks.HeldoutFreeRate
  - --trainer.callbacks.every_n_epochs=1
  - --trainer.callbacks+=lit_symplan.eval.callbacks.EpochsToLevel
  - --trainer.callbacks.levels=[10,20,30,40,50]
cell_args:      # torch.compile is wired for the DilatedTCN trunk only; the SO(2) trunk runs eager
  reduced_so2: [--model.compile=false]
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8}

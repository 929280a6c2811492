# The reduced frame + SO(2) backbone cell of the frame x architecture grid (question 2: does
# equivariance add on top of the reduction?), which configs/grids/equivariant_cpu.yaml does not
# train, with recipe_cpu's arguments exactly (configs/grids/recipe_cpu.yaml: same data, recipe,
# 8 epochs), both seeds, so that its contrasts have evaluation files on the same problems for the
# paired bootstrap. world and reduced: seed 0 is the shipped pair (checkpoints/*_recipe_cpu.ckpt),
# seed 1 is configs/grids/equivariant_base_seed1_cpu.yaml.
#   python -m lit_symplan generate --config configs/data/cpu.yaml --workers 2
#   python -m lit_symplan sweep --grid configs/grids/equivariant_base_cpu.yaml --parallel 2   # resumable
name: equivariant_base_cpu
out: runs/equivariant_base_cpu
scale: configs/scale/cpu.yaml
cells: [reduced_so2]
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

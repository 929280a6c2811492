# Is the gap between the world-frame SO(3) model and the reduced frame still moving at 8 epochs?
# The same cells at 16 epochs (14,992 steps, each run its own warm-up + cosine schedule, so not a
# continuation of the 8-epoch runs), two seeds, eager as the shipped reduced pair and
# recipe_epochs were trained. The plain world model is flat from 8 to 16 epochs in recipe_epochs
# (RESULTS.md 2.3), so it is not rerun here.
#   python -m lit_symplan generate --config configs/data/cpu.yaml --workers 2
#   python -m lit_symplan sweep --grid configs/grids/equivariant_16ep_cpu.yaml --parallel 2   # resumable
name: equivariant_16ep_cpu
out: runs/equivariant_16ep_cpu
scale: configs/scale/cpu.yaml
cells: [world_equivariant, reduced]
seeds: [0, 1]
threads_per_run: 1
checkpoint: last
fit_args:
  - --config=configs/recipe/cpu.yaml
  - --trainer.max_epochs=16
  - --data.batch_size=128
  - --data.num_workers=0
  - --model.compile=false
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
  - --trainer.callbacks+=lit_symplan.eval.callbacks.HeldoutFreeRate
  - --trainer.callbacks.every_n_epochs=1
  - --trainer.callbacks+=lit_symplan.eval.callbacks.EpochsToLevel
  - --trainer.callbacks.levels=[10,20,30,40,50]
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8}

# The clutter replication at paper scale: the converged world and reduced runs of
# configs/grids/paper_converged.yaml (same out, same fit arguments, so their finished fits are
# reused) evaluated on freshly generated layouts with 8 / 16 / 24 obstacles.
# Run after paper_converged: python -m lit_symplan sweep --grid configs/grids/paper_clutter.yaml
name: paper_clutter
out: runs/paper_converged
scale: configs/scale/paper.yaml
cells: [world, reduced]
seeds: [0, 1, 2]
threads_per_run: 8
fit_args:
  - --trainer.max_epochs=300
  - --trainer.callbacks+=lit_symplan.eval.callbacks.HeldoutFreeRate
  - --trainer.callbacks.every_n_epochs=10
  - --trainer.callbacks+=lit_symplan.eval.callbacks.EpochsToLevel
  - --trainer.callbacks.levels=[10,20,30,40,50]
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8, device: cuda, tag: "train_envs=60"}
extra_evaluations:
  clutter8: {clutter: 8, no-residual: true}
  clutter16: {clutter: 16, no-residual: true}
  clutter24: {clutter: 24, no-residual: true}

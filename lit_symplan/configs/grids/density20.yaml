# The paper's smallest scaling cell at its density, with the adopted recipe: 20 training
# environments x 600 pairs x 30 paths, 20 epochs, 2 seeds matched across arms; the headline
# pair and the 2x2 with local geometry. 56k steps a run at batch 128 (about 1.5 h on one core
# of the development machine with local geometry, minutes on a GPU). Data first:
#   python -m lit_symplan generate --config configs/data/density20.yaml --workers N
# then: python -m lit_symplan sweep --grid configs/grids/density20.yaml --parallel 2
name: density20
out: runs/density20
scale: configs/scale/cpu.yaml
cells: [world, reduced, world_local, reduced_local]
seeds: [0, 1]
threads_per_run: 1
fit_args:
  - --config=configs/recipe/cpu.yaml
  - --data.root=data/density20
  - --data.train_envs=20
  - --data.val_envs=1
  - --trainer.max_epochs=20
  - --trainer.logger=lightning.pytorch.loggers.CSVLogger
  - --trainer.logger.save_dir={run_dir}
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8, tag: "train_envs=20"}

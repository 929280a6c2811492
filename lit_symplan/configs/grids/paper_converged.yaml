# The paper's main tables at 60 environments, trained out (Tables "three ways", "2x2",
# "replications"), for a GPU machine: every cell, three seeds matched across arms, up to 300
# epochs with the best-validation checkpoint (the paper's DDPM row is 300 epochs; its flow
# matching rows converge earlier). The held-out curve every 10 epochs feeds Fig. 2b (epochs to
# level, SO(2) backbone vs the unconstrained model). Frame averaging is evaluated on the reduced
# checkpoints (evaluate --frame-averaging 8). World and reduced are also evaluated at clutter
# 8/16/24 by configs/grids/paper_clutter.yaml. Data: generate --config configs/data/paper.yaml
# Run: python -m lit_symplan sweep --grid configs/grids/paper_converged.yaml [--backend ray]
name: paper_converged
out: runs/paper_converged
scale: configs/scale/paper.yaml
cells: [world, query_conditioned, translation, reduced, world_se3_aug, reduced_roll_aug,
        reduced_so2, world_local, reduced_local, reduced_so2_local, world_ddpm, reduced_ddpm]
seeds: [0, 1, 2]
threads_per_run: 8
fit_args:
  - --trainer.max_epochs=300
  - --trainer.callbacks+=lit_symplan.eval.callbacks.HeldoutFreeRate
  - --trainer.callbacks.every_n_epochs=10
  - --trainer.callbacks+=lit_symplan.eval.callbacks.EpochsToLevel
  - --trainer.callbacks.levels=[10,20,30,40,50]
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8, device: cuda, tag: "train_envs=60"}

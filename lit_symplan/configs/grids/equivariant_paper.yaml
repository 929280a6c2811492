# The frame x architecture grid of configs/grids/equivariant_cpu.yaml at the paper's scale, for a
# GPU machine: the eight cells (world / reduced, each with the plain, the equivariant backbone
# and local geometry), three seeds matched across cells, 300 epochs with the best-validation
# checkpoint as configs/grids/paper_converged.yaml trains the paper's cells, the held-out curve
# every 10 epochs (convergence speed: epochs to each level). The paper scale's channels are the
# plain trunk's: the SO(3) backbone then has 1,346,884 parameters (1,347,192 with local geometry)
# against the plain network's 2.16M, as the SO(2) backbone is smaller at the same channels.
# Data: generate --config configs/data/paper.yaml
# Run: python -m lit_symplan sweep --grid configs/grids/equivariant_paper.yaml [--backend ray]
name: equivariant_paper
out: runs/equivariant_paper
scale: configs/scale/paper.yaml
cells: [world, world_equivariant, reduced, reduced_so2,
        world_local, world_equivariant_local, reduced_local, reduced_so2_local]
seeds: [0, 1, 2]
threads_per_run: 8
fit_args:
  - --trainer.max_epochs=300
  - --trainer.callbacks+=lit_symplan.eval.callbacks.HeldoutFreeRate
  - --trainer.callbacks.every_n_epochs=10
  - --trainer.callbacks+=lit_symplan.eval.callbacks.EpochsToLevel
  - --trainer.callbacks.levels=[10,20,30,40,50]
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8, device: cuda, tag: "train_envs=60"}

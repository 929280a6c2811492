# The paper's scaling grid (Sec. "Scaling", Fig. 2a), for a GPU machine: world, translation-only,
# reduced and world + SE(3) augmentation at 20 / 60 / 125 / 240 training environments, a fixed
# 20-epoch budget, three seeds matched across arms. The paper's largest cell is 250 envs; ours is
# 240 because envs 240..249 are this repository's validation set (the DataModule never trains on
# them), and the held-out 250..299 are never touched. Data: generate --config configs/data/paper.yaml
# Run: python -m lit_symplan sweep --grid configs/grids/paper_scaling.yaml [--backend ray]
name: paper_scaling
out: runs/paper_scaling
scale: configs/scale/paper.yaml
cells: [world, translation, reduced, world_se3_aug]
seeds: [0, 1, 2]
threads_per_run: 8
fit_args:
  - --trainer.max_epochs=20
  - --trainer.callbacks+=lit_symplan.eval.callbacks.HeldoutFreeRate
  - --trainer.callbacks.every_n_epochs=5
vary:
  train_envs: {arg: --data.train_envs, values: [20, 60, 125, 240]}
evaluate: {envs: "250-299", pairs: 10, samples: 20, steps: 8, device: cuda}

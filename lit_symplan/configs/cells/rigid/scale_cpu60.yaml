# The rigid cells at the point mass's CPU scale of data: the rigid_cpu60 preset (envs 0-59 train,
# 240-249 validation; 24,000 training paths, 187 steps of 128 an epoch), the CPU-size trunk of
# configs/base.yaml. Compose with the recipe (40 epochs = 7,480 steps, the point mass's 8-epoch
# budget at 60 environments):
#   fit --config configs/cells/rigid/<cell>.yaml --config configs/cells/rigid/scale_cpu60.yaml --config configs/recipe/cpu.yaml
trainer:
  max_epochs: 40
  log_every_n_steps: 20
  default_root_dir: runs/rigid60
data:
  root: data/rigid_cpu60
  train_envs: 60
  val_envs: 10
  batch_size: 128
model:
  warmup_steps: 100

# CPU scale of the arm cells: the arm_cpu data preset (envs 0-25 train, 26-29 validation),
# 20 epochs, the CPU-size trunk of configs/base.yaml.
trainer:
  max_epochs: 20
  log_every_n_steps: 10
  default_root_dir: runs/arm
data:
  root: data/arm_cpu
  train_envs: 26
  val_envs: [26, 27, 28, 29]
  batch_size: 128
model:
  warmup_steps: 100

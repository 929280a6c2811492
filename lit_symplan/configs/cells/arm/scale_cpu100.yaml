# The arm cells on the arm_cpu100 data preset (envs 0-89 train, 90-99 validation; 14,400 training
# paths, 113 steps of 128 an epoch), the CPU-size trunk of configs/base.yaml. 40 epochs = 4,520
# steps, about the 4,800 of the arm_cpu grid's 150 epochs.
trainer:
  max_epochs: 40
  log_every_n_steps: 20
  default_root_dir: runs/arm100
data:
  root: data/arm_cpu100
  train_envs: 90
  val_envs: [90, 91, 92, 93, 94, 95, 96, 97, 98, 99]
  batch_size: 128
model:
  warmup_steps: 100

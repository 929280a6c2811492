# CPU scale: the rigid_cpu data preset, 20 epochs (paper's first budget), CPU-size trunk.
trainer:
  max_epochs: 20
data:
  root: data/rigid_cpu
  train_envs: 26
  val_envs: [26, 27, 28, 29]
  batch_size: 128

# The CPU reproduction scale (2 cores): `generate --config configs/data/cpu.yaml` (envs 0-59
# train, 240-249 validation), the CPU-size network (read by lit_symplan.models.sizes.CPU).
trainer:
  max_epochs: 20
  precision: 32-true
data:
  root: data/cpu
  train_envs: 60
  val_envs: 10
  batch_size: 128
  num_workers: 1
model:
  field:
    init_args:
      network:
        init_args:
          channels: 64
          n_blocks: 5
          time_dim: 64
          encoder:
            init_args: {hidden: 128, out_dim: 128, n_layers: 3}

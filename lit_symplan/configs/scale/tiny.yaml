# Seconds on one core: tests and smoke runs, on `generate --config configs/data/tiny.yaml`
# (envs 0-3 for training, 248-249 for validation).
trainer:
  max_epochs: 2
  log_every_n_steps: 1
data:
  root: data/tiny
  train_envs: 4
  val_envs: 2
  batch_size: 32
model:
  field:
    init_args:
      network:
        init_args:
          channels: 16
          n_blocks: 2
          time_dim: 16
          encoder:
            init_args: {hidden: 32, out_dim: 32, n_layers: 2}
  warmup_steps: 5
  ema_decay: 0.9

# Seconds on one core (tests / smoke runs) on `python -m lit_symplan generate --config configs/data/arm_tiny.yaml`
# (envs 0-1 for training, 2 for validation).
trainer:
  max_epochs: 2
  log_every_n_steps: 1
  default_root_dir: runs/arm
data:
  root: data/arm_tiny
  train_envs: 2
  val_envs: [2]
  batch_size: 4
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

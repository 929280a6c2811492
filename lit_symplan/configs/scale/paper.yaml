# The paper's scale (Sec. 4.1): the 2.16M-parameter network (read by lit_symplan.models.sizes.PAPER),
# the first 60 of envs 0..249 for training, 240..249 for validation, GPU batch sizes;
# the network in bf16 where the hardware runs it natively (model.precision auto).
trainer:
  max_epochs: 20
  precision: 32-true
  log_every_n_steps: 50
data:
  root: data/paper
  train_envs: 60
  val_envs: [240, 241, 242, 243, 244, 245, 246, 247, 248, 249]
  batch_size: 512
  num_workers: 8
  pin_memory: true
model:
  precision: auto
  field:
    init_args:
      network:
        init_args:
          channels: 176
          n_blocks: 8
          time_dim: 116
          encoder:
            init_args: {hidden: 256, out_dim: 128, n_layers: 3}
  lr: 1.0e-3
  warmup_steps: 500

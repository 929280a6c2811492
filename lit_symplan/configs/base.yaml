# Shared defaults of every learned-planner cell (read first by `fit/validate/test`; cell and
# scale files given with --config override it). Model default: reduced frame, flow matching,
# the CPU-size network. Cell files hold only their difference from this file; values one part
# determines for another (the network's cond_dim from the frame, data.seed from
# seed_everything) are linked by the CLI, not written here.
seed_everything: 0
trainer:
  max_epochs: 20
  gradient_clip_val: 1.0
  precision: 32-true
  log_every_n_steps: 20
  default_root_dir: runs
  num_sanity_val_steps: 0
data:
  class_path: lit_symplan.data.datamodule.ExpertDataModule
  init_args:
    root: data/cpu
    train_envs: 60
    val_envs: 10
    batch_size: 128
    num_workers: 0
    paths_per_pair: null
    val_paths_per_pair: 1
model:
  name: reduced
  field:
    class_path: lit_symplan.models.VelocityField
    init_args:
      frame:
        class_path: lit_symplan.frames.Reduced
      network:
        class_path: lit_symplan.models.DilatedTCN
        init_args:
          channels: 64
          n_blocks: 5
          dilations: [1, 2, 4, 8, 16, 32]
          time_dim: 64
          local_geometry: false
          encoder:
            class_path: lit_symplan.models.PointNetEncoder
            init_args: {hidden: 128, out_dim: 128, n_layers: 3}
  objective:
    class_path: lit_symplan.objectives.FlowMatching
    init_args: {steps: 8}
  augmentation: null
  lr: 1.0e-3
  weight_decay: 1.0e-4
  warmup_steps: 200
  min_lr_ratio: 0.05
  ema_decay: 0.999

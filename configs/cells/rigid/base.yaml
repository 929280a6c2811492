# Rigid L-body (SE(3)) cells: shared defaults, read first by `python -m lit_symplan.rigid.train`.
# Reduced pose frame, flow matching on R^3 x SO(3), the CPU-size trunk (models.sizes.CPU) with
# 9 inputs / 6 outputs per waypoint. cond_dim is linked from the frame (not written here).
seed_everything: 0
trainer:
  max_epochs: 20
  gradient_clip_val: 1.0
  precision: 32-true
  log_every_n_steps: 10
  default_root_dir: runs/rigid
  num_sanity_val_steps: 0
  enable_progress_bar: true
data:
  root: data/rigid_cpu
  train_envs: 26
  val_envs: [26, 27, 28, 29]
  batch_size: 128
  num_workers: 0
  val_paths_per_pair: 1
model:
  name: rigid_reduced
  field:
    class_path: lit_symplan.rigid.PoseVelocityField
    init_args:
      frame:
        class_path: lit_symplan.rigid.PoseFrame
        init_args:
          frame: {class_path: lit_symplan.frames.Reduced}
      network:
        class_path: lit_symplan.rigid.PoseTCN
        init_args:
          channels: 64
          n_blocks: 5
          dilations: [1, 2, 4, 8, 16, 32]
          time_dim: 64
          encoder:
            class_path: lit_symplan.models.PointNetEncoder
            init_args: {hidden: 128, out_dim: 128, n_layers: 3}
  objective:
    class_path: lit_symplan.rigid.PoseFlowMatching
    init_args: {steps: 8, prior_std: 0.2, prior_rot_std: 0.5, rot_weight: 1.0}
  augmentation: null
  lr: 1.0e-3
  weight_decay: 1.0e-4
  warmup_steps: 100
  min_lr_ratio: 0.05
  ema_decay: 0.999

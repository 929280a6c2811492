# Paper Sec. 3.4, data mechanism in the world frame: random SE(3) copies of each problem.
model:
  name: world_se3_aug
  field:
    init_args:
      frame: {class_path: lit_symplan.frames.World}
  augmentation:
    class_path: lit_symplan.frames.SE3Augmentation
    init_args: {translation_scale: 0.5}

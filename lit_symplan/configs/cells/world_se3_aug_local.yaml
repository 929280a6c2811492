# World frame + random SE(3) copies of each problem, with local geometry.
model:
  name: world_se3_aug_local
  field:
    init_args:
      frame: {class_path: lit_symplan.frames.World}
      network:
        init_args: {local_geometry: true}
  augmentation:
    class_path: lit_symplan.frames.SE3Augmentation
    init_args: {translation_scale: 0.5}

# Reduced frame + random rolls about the s-g axis, with local geometry.
model:
  name: reduced_roll_aug_local
  field:
    init_args:
      network:
        init_args: {local_geometry: true}
  augmentation: {class_path: lit_symplan.frames.RollAugmentation}

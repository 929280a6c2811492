# Paper Sec. 3.4, data mechanism for the residual SO(2): random rolls about the s-g axis.
model:
  name: reduced_roll_aug
  augmentation: {class_path: lit_symplan.frames.RollAugmentation}

# Paper Sec. 4: recentred at m, not rotated (the three translations only).
model:
  name: translation
  field:
    init_args:
      frame: {class_path: lit_symplan.frames.Translation}

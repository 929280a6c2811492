# Paper Sec. 3.2 "world frame": the network sees world coordinates and (s, g).
model:
  name: world
  field:
    init_args:
      frame: {class_path: lit_symplan.frames.World}

# Paper replication: DDPM at matched network evaluations (8), world frame.
model:
  name: world_ddpm
  field:
    init_args:
      frame: {class_path: lit_symplan.frames.World}
  objective:
    class_path: lit_symplan.objectives.DDPM
    init_args: {steps: 8}

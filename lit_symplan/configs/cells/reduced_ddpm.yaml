# Paper replication: DDPM at matched network evaluations (8), reduced frame.
model:
  name: reduced_ddpm
  objective:
    class_path: lit_symplan.objectives.DDPM
    init_args: {steps: 8}

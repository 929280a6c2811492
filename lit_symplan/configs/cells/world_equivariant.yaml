# The experiment after the paper's (its Limitations): the symmetry by architecture in the world
# frame. The world frame hands the network (s, g); the SO(3) backbone reads every position
# relative to the query and turns with the whole problem, so the field is SE(3)-equivariant
# with no frame reduction (lit_symplan/models/so3.py).
model:
  name: world_equivariant
  field:
    init_args:
      frame: {class_path: lit_symplan.frames.World}
      network:
        class_path: lit_symplan.models.SO3EquivariantTCN
        init_args:
          encoder: {class_path: lit_symplan.models.SO3PointNetEncoder}

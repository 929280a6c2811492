# Paper Sec. 3.4, weight mechanism: the SO(2)-equivariant backbone in the reduced frame.
model:
  name: reduced_so2
  field:
    init_args:
      network:
        class_path: lit_symplan.models.SO2EquivariantTCN
        init_args:
          encoder: {class_path: lit_symplan.models.SO2PointNetEncoder}

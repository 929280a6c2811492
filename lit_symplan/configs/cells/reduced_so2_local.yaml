# Paper Table twobytwo, best cell: reduced frame, SO(2) backbone, local geometry.
model:
  name: reduced_so2_local
  field:
    init_args:
      network:
        class_path: lit_symplan.models.SO2EquivariantTCN
        init_args:
          local_geometry: true
          encoder: {class_path: lit_symplan.models.SO2PointNetEncoder}

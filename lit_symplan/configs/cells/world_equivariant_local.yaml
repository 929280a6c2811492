# world_equivariant with local geometry: the signed distance (a scalar) and its gradient (a
# vector) at each waypoint, fed to the SO(3) backbone as what they are.
model:
  name: world_equivariant_local
  field:
    init_args:
      frame: {class_path: lit_symplan.frames.World}
      network:
        class_path: lit_symplan.models.SO3EquivariantTCN
        init_args:
          local_geometry: true
          encoder: {class_path: lit_symplan.models.SO3PointNetEncoder}

# Paper Sec. 4 (Table twobytwo): world frame + per-waypoint signed distance and gradient.
model:
  name: world_local
  field:
    init_args:
      frame: {class_path: lit_symplan.frames.World}
      network:
        init_args: {local_geometry: true}

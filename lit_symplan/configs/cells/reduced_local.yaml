# Paper Sec. 4 (Table twobytwo): reduced frame + per-waypoint signed distance and gradient.
model:
  name: reduced_local
  field:
    init_args:
      network:
        init_args: {local_geometry: true}

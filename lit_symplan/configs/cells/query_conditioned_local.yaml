# The query-conditioned control with local geometry: world frame, the encoder sees (s, g),
# each waypoint also gets its signed distance and gradient.
model:
  name: query_conditioned_local
  field:
    init_args:
      frame: {class_path: lit_symplan.frames.QueryConditioned}
      network:
        init_args:
          local_geometry: true
          encoder:
            init_args: {query_dim: 6}

# Paper Sec. 4 control: world frame, the encoder also sees (s, g) beside every obstacle.
model:
  name: query_conditioned
  field:
    init_args:
      frame: {class_path: lit_symplan.frames.QueryConditioned}
      network:
        init_args:
          encoder:
            init_args: {query_dim: 6}

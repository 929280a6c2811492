# Translation-only frame (recentred at m, not rotated) with local geometry.
model:
  name: translation_local
  field:
    init_args:
      frame: {class_path: lit_symplan.frames.Translation}
      network:
        init_args: {local_geometry: true}

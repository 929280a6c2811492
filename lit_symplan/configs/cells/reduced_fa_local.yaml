# Reduced frame averaged over k rolls (trained averaged), with local geometry.
model:
  name: reduced_fa_local
  field:
    init_args:
      frame:
        class_path: lit_symplan.frames.FrameAveraging
        init_args:
          frame: {class_path: lit_symplan.frames.Reduced}
          k: 8
      network:
        init_args: {local_geometry: true}

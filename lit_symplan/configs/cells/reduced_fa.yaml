# Paper Sec. 3.4, inference mechanism: average the field over k rolls of the reduced frame.
model:
  name: reduced_fa
  field:
    init_args:
      frame:
        class_path: lit_symplan.frames.FrameAveraging
        init_args:
          frame: {class_path: lit_symplan.frames.Reduced}
          k: 8

# Rigid body, reduced frame with frame averaging over 8 rolls (trained through the average).
model:
  name: rigid_reduced_fa
  field:
    init_args:
      frame:
        class_path: lit_symplan.rigid.PoseFrameAveraging
        init_args:
          k: 8
          frame:
            class_path: lit_symplan.rigid.PoseFrame
            init_args:
              frame: {class_path: lit_symplan.frames.Reduced}

# Rigid body, reduced frame with frame averaging over 8 rolls (trained through the average).
model:
  name: rigid_reduced_fa
  field:
    init_args:
      frame:
        class_path: lit_symplan.frames.FrameAveraging
        init_args:
          k: 8
          frame:
            class_path: lit_symplan.frames.Reduced
            init_args:
              space: {class_path: lit_symplan.geometry.SE3Poses}

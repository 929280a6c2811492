# Rigid body, world frame (paper Table replications, "World" column).
model:
  name: rigid_world
  field:
    init_args:
      frame:
        class_path: lit_symplan.rigid.PoseFrame
        init_args:
          frame: {class_path: lit_symplan.frames.World}

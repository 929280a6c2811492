# Rigid body, world frame (paper Table replications, "World" column); see reduced.yaml.
model:
  name: rigid_world
  field:
    init_args:
      frame:
        class_path: lit_symplan.frames.World
        init_args:
          space: {class_path: lit_symplan.geometry.SE3Poses}   # the rigid body: poses in SE(3)

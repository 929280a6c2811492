# Panda, the reduced frame of the arm: the base-yaw reduction (frames/base_yaw.py BaseYaw) removes
# theta = (s1 + g1) / 2 from q1 and turns the scene by Rz(-theta), so the field is exactly
# equivariant under turns about the base axis; see world.yaml for the rest.
model:
  name: arm_base_yaw
  field:
    init_args:
      frame:
        class_path: lit_symplan.frames.BaseYaw
        init_args:
          space: {class_path: lit_symplan.geometry.ArmJoints}   # the Panda: joint angles (rad)

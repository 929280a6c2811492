# Panda, world frame: the network sees the raw joint angles, the raw tabletop scene and (s, g)
# (frames/base_yaw.py JointWorld, the baseline of base_yaw.yaml). An arm cell is its frame on the
# state space ArmJoints: every waypoint 7 joint angles; the network's cond_dim (14),
# state_features (7) and velocity_dim (7) are linked from that frame. Data, schedule and run
# directory come with the scale file (scale_tiny.yaml, scale_cpu.yaml).
model:
  name: arm_world
  field:
    init_args:
      frame:
        class_path: lit_symplan.frames.JointWorld
        init_args:
          space: {class_path: lit_symplan.geometry.ArmJoints}   # the Panda: joint angles (rad)

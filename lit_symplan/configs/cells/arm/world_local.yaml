# Panda, the world frame (see world.yaml) + local geometry: every waypoint also reads [d, grad d] at
# each of the 37 spheres that move with the arm, placed by forward kinematics of the frame's joint
# angles in the scene of the same frame (148 numbers; ArmJoints.geometry_points).
model:
  name: arm_world_local
  field:
    init_args:
      frame:
        class_path: lit_symplan.frames.JointWorld
        init_args:
          space: {class_path: lit_symplan.geometry.ArmJoints}   # the Panda: joint angles (rad)
      network:
        init_args: {local_geometry: true}

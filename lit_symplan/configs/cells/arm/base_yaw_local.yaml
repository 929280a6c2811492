# Panda, base_yaw frame + local geometry: every waypoint also reads [d, grad d] at each of the 37
# spheres that move with the arm (forward kinematics of the frame's joint angles, the scene in the
# same frame; 148 numbers, ArmJoints.geometry_points). Compose after base_yaw.yaml:
#   fit --config configs/cells/arm/base_yaw.yaml --config configs/cells/arm/base_yaw_local.yaml --config configs/cells/arm/scale_cpu.yaml ...
model:
  name: arm_base_yaw_local
  field:
    init_args:
      network:
        init_args: {local_geometry: true}

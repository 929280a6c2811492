# Rigid body, reduced frame (paper Table replications, "Reduced" column). A rigid cell is its
# frame on the state space SE3Poses: every waypoint a pose (x, y, z, qw, qx, qy, qz); the
# network's cond_dim, state_features (9) and velocity_dim (6) are linked from that frame. Data,
# schedule and run directory come with the scale file (scale_cpu.yaml, scale_tiny.yaml).
model:
  name: rigid_reduced
  field:
    init_args:
      frame:
        class_path: lit_symplan.frames.Reduced
        init_args:
          space: {class_path: lit_symplan.geometry.SE3Poses}   # the rigid body: poses in SE(3)

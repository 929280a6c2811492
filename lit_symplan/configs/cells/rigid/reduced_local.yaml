# Rigid body, reduced frame + local geometry (paper Sec. 5.3 on the second state space): every
# waypoint reads [d, grad d] at each of the body's five sphere centres (20 numbers, computed in
# the frame; models/local_geometry.py). Compose like reduced.yaml, e.g. with the recipe:
#   fit --config configs/cells/rigid/reduced_local.yaml --config configs/cells/rigid/scale_cpu.yaml --config configs/recipe/cpu.yaml
model:
  name: rigid_reduced_local
  field:
    init_args:
      frame:
        class_path: lit_symplan.frames.Reduced
        init_args:
          space: {class_path: lit_symplan.geometry.SE3Poses}   # the rigid body: poses in SE(3)
      network:
        init_args: {local_geometry: true}

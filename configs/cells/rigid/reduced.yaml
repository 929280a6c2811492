# Rigid body, reduced frame (paper Table replications, "Reduced" column). The base is this cell.
model:
  name: rigid_reduced

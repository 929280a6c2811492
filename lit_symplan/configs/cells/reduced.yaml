# Paper Eq. (reduction): the (s, g) query frame. The base config is this cell.
model:
  name: reduced

# The paper's case (Sec. IV): the 25.24 L hemispherical dome, 8 UAVs carrying 4 L each.
mesh: dome
mesh_units: m
fleet:
  count: 8
  capacity_l: [4.0]
search:
  cost: lookahead     # 'cv' reproduces the paper's plain coefficient of variation
  seed: 0

# Built-in mesh 'arch' with a fleet sized for it: 6 UAVs carrying 6 L each.
mesh: arch
mesh_units: m
fleet:
  count: 6
  capacity_l: [6]
search:
  cost: lookahead
  seed: 0

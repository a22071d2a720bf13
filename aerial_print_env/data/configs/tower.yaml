# Built-in mesh 'tower' with a fleet sized for it: 8 UAVs carrying 4 L each.
mesh: tower
mesh_units: m
fleet:
  count: 8
  capacity_l: [4]
search:
  cost: lookahead
  seed: 0

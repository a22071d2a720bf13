# Built-in mesh 'box' with a fleet sized for it: 4 UAVs carrying 7 L each.
mesh: box
mesh_units: m
fleet:
  count: 4
  capacity_l: [7]
search:
  cost: lookahead
  seed: 0

# Built-in mesh 'bridge' (two piers and a deck over a free span, soffits leaning 60 degrees out
# from vertical: overhangs for horizontal layers) with a small fleet like the dome's: 6 UAVs
# carrying 4 L each for its 19.8 L. slicer.mode auto gives every chunk the build direction with
# the least unsupported overhang (a tilt towards the span's centre for the halves of the arch).
mesh: bridge
mesh_units: m
fleet:
  count: 6
  capacity_l: [4.0]
search:
  cost: lookahead
  seed: 0
slicer:
  mode: auto

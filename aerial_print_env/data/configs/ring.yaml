# The concurrent print: the built-in ring (a low circular wall, mean radius 3 m, 3 cm x 4.8 cm,
# 27.1 L), printed by the paper's fleet of 8 UAVs carrying 4 L each (32 L in all).
#
# Why a ring. On the dome every pair of chunks is closer than the separation D (1.47 m for the
# default airframe), so only one UAV prints at a time. The ring is 6 m across, four D: cut into
# eight arcs of about 3.4 L (search.max_chunk_volume_l: 3.6 forces at least eight), every other
# arc is D apart from its neighbours but one (the gap between arcs i and i + 2 is a whole arc,
# a chord of about 2.3 m), so four arcs print at once, in two waves of four. Eight arcs in a cycle
# admit no more than four at once (adjacent arcs touch). The chunker's concurrency term
# (search.weight_concurrency) steers it to radial cuts (arcs) rather than anything else.
#
# The home pads stand on a circle of 4.5 m, 1.5 m outside the wall (a parked UAV's half span is
# 0.45 m), 3.4 m apart; the failure site widens to hold them (sim.world.site_for_pads).
#
#   aerial-print plan --config configs/ring.yaml --slice --out runs/ring
#   aerial-print simulate runs/ring --max-seconds 300
#   aerial_print_env.parallel_env(preset="concurrent")   # the multi-agent preset built on it
mesh: ring
mesh_units: m
fleet:
  count: 8
  capacity_l: [4.0]
  pad_radius: 5.0
search:
  cost: lookahead
  seed: 0
  max_chunk_volume_l: 3.6
  weight_concurrency: 1.0
  concurrency_scope: ground
schedule:
  mode: parallel

# The large shelter: a 3 m dome shell with a 3 cm wall (415 L), printed by 64 UAVs carrying 8 L each
# (512 L in all, so the chunker makes 52 chunks of about 8 L, one per UAV, 12 UAVs spare).
#
# Why this shelter and this fleet. A 3 cm wall (t / R = 1 / 50) is what a thin ferrocement or
# fibre-reinforced cementitious shell of this span uses (ferrocement shells are typically 25-40 mm).
# What limits a parallel print is the separation D between concurrently printing UAVs against the
# dome's 3 m: the upper dome has room for one or two UAVs at a time, so a fleet of many small UAVs
# beats a few heavy-lifters (48 x 20 L on a 6 cm wall needed D = 2.04 m and printed at best 1.34x
# faster than one at a time). The fleet size is capped at 64, so the wall sets the tank: 64 x 8 L.
#
# The airframe is sized to lift its full tank: 3.4 kg frame + 0.5 kg tank + 0.3 kg arm + 8 kg
# material = 12.2 kg (119.7 N) against four rotors of 60 N (thrust-to-weight 2.0). At the tip speed
# of a 13.5-inch propeller giving 35 N, thrust grows with the disc area, so 60 N takes a 17.7-inch
# propeller (radius 0.225 m) on a 0.33 m arm (adjacent discs 0.47 m apart, clear): half span
# s = 0.555 m. Inertia scaled from the default airframe by mass x arm^2. The separation is then
# D = 2 (s + r) + m = 2 (0.555 + 0.078) + 0.2 = 1.47 m (r: the arm's reach with 10 deg body tilt,
# m: fleet.safety_margin). The 64 home pads stand on a 15 m circle, 1.47 m apart, so parked UAVs
# keep clear of each other (2 s + m = 1.31 m).
#
# The chunker's schedule-aware term (search.weight_concurrency) is on: it prefers cuts that leave
# many ground chunks printable at once (D apart), a ring around the base, with the rest above them.
#
#   aerial-print plan --config configs/shelter.yaml --out runs/shelter
mesh: shelter
fleet:
  count: 64
  capacity_l: [8.0]
  pad_radius: 15.0
  safety_margin: 0.2
  uav:
    mass: 3.4
    inertia: [0.10, 0.10, 0.165]
    rotor_arm: 0.33
    rotor_radius: 0.225
    max_rotor_thrust: 60.0
    tank_mass: 0.5
search:
  max_rounds: 80
  time_limit_s: 300.0
  weight_concurrency: 0.3
  concurrency_scope: ground
schedule:
  mode: parallel
  transit_speed: 0.5

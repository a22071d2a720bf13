# The large shelter: a 3 m dome shell with a 6 cm wall (813 L), printed by 48 heavy-lift UAVs
# carrying 20 L each (960 L in all, so the chunker makes about 41 chunks of ~20 L).
#
# The airframe is sized to lift its tank: 6 kg frame + 1 kg tank + 0.3 kg arm + 20 kg material
# = 27.3 kg (268 N), four rotors of 135 N (thrust-to-weight 2.0). At the tip speed of the default
# 13.5-inch propeller (35 N), thrust grows with the disc area, so 135 N takes a 26.5-inch propeller
# (radius 0.34 m) on a 0.50 m arm (adjacent discs clear): half span s = 0.84 m. The separation between
# concurrently printing UAVs is then D = 2 (s + r) + m = 2 (0.84 + 0.078) + 0.2 = 2.04 m
# (r: the arm's reach with 10 deg body tilt, m: fleet.safety_margin).
# The 48 home pads stand on a 15 m circle, 1.96 m apart, so parked UAVs keep clear of each other.
#
#   aerial-print plan --config configs/shelter.yaml --out runs/shelter
mesh: shelter
fleet:
  count: 48
  capacity_l: [20.0]
  pad_radius: 15.0
  safety_margin: 0.2
  uav:
    mass: 6.0
    inertia: [0.4, 0.4, 0.7]
    rotor_arm: 0.50
    rotor_radius: 0.34
    max_rotor_thrust: 135.0
    tank_mass: 1.0
search:
  max_rounds: 60
  time_limit_s: 300.0
schedule:
  mode: parallel
  transit_speed: 0.5

# The large shelter: a 3 m dome shell with a 3 cm wall (415 L), printed by 64 UAVs carrying 8 L each
# (512 L in all). The chunker makes 156 chunks of 2.66 L (search.max_chunk_volume_l: 3); three fit in
# one tank, and the scheduler shares them among the UAVs as suits the schedule; see "Chunk size" below.
#
# Why this shelter and this fleet. A 3 cm wall (t / R = 1 / 50) is what a thin ferrocement or
# fibre-reinforced cementitious shell of this span uses (ferrocement shells are typically 25-40 mm).
# What limits a parallel print is the separation D between concurrently printing UAVs against the
# dome's 3 m: the upper dome has room for one or two UAVs at a time, so a fleet of many small UAVs
# beats a few heavy-lifters (48 x 20 L on a 6 cm wall needed D = 2.04 m and printed at best 1.34x
# faster than one at a time). The fleet size is capped at 64, so the wall sets the tank: 64 x 8 L.
#
# The airframe is sized to lift its full tank: 3.4 kg frame + 0.5 kg tank + 0.4 kg arm + 8 kg
# material = 12.3 kg (120.7 N) against four rotors of 60.0 N (thrust-to-weight 1.99): 17.7-inch
# propellers (radius 0.225 m) at up to 6,250 rpm (tip Mach 0.43) give C_T rho n^2 D^4 = 0.11 x 1.225
# x 104.2^2 x 0.45^4 = 60.0 N each (fleet.uav docstring), on a 0.33 m arm (adjacent discs 0.47 m
# apart, clear): half span s = 0.555 m. Inertia scaled from the default airframe by mass x arm^2
# (the arm's point mass at the nozzle is added by the model).
#
# The arm. A UAV prints with its rotor discs hanging (arm length - propeller radius) above the
# nozzle and reaching s = 0.555 m around it, so a neighbour chunk printed earlier must not rise that
# far above any point of a chunk within s (planning.clearance). With the default 0.45 m arm (0.225 m
# of clearance) 2,898 chunk pairs block each other's rotors, 190 both ways, and the first whole print
# lost six UAVs to finished neighbours and their wrecks (benchmarks/results/shelter_clearance.txt).
# A chunk resting on a 45-degree cut of another has that one's high side rising up to s above it
# within the rotors' reach, so the arm must clear s + the propeller radius = 0.78 m; 0.75 m gave a
# cycle of rests-on and clearance edges on this chunking. The arm is 0.85 m (0.25 m to the joint,
# 0.60 m on to the nozzle: a carbon tube and the hose, 0.4 kg with the extruder), and
# schedule.rotor_clearance: order makes the print order put a chunk before every neighbour that would
# block it. The separation is then D = 2 (s + r) + m = 2 (0.555 + 0.148) + 0.2 = 1.61 m (r: the
# arm's reach with 10 deg body tilt, m: fleet.safety_margin). The 64 home pads stand on a 15 m
# circle, 1.47 m apart, so parked UAVs keep clear of each other (2 s + m = 1.31 m).
#
# The chunker's schedule-aware term (search.weight_concurrency) is on: it prefers cuts that leave
# many ground chunks printable at once (D apart), a ring around the base, with the rest above them.
#
# Chunk size. A tank is a capacity, not a chunk size: a UAV may print several chunks, its material
# used up as it prints. What limits this print is D against the dome, not material: two chunks print
# at once only when their footprints are D apart, so a chunk's own width adds to D, and near the top
# (where everything lies within D of everything) smaller chunks let the cap be finished piece by
# piece while the last of the walls below are still printing. Measured before the 0.85 m arm (same fleet, D, seed;
# parallel / sequential / lower bound in hours, one order search, print times estimated from the
# material, as the benchmark did before it ran the CLI's sliced path; README for the G-code
# figures): 52 x 8 L (one per tank, weight 0.3): 11.46 / 20.01 / 9.99; weight 1.0: 104 x 4 L: 10.54
# / 20.82 / 9.06; 156 x 2.66 L: 10.23 / 21.63 / 9.12 (10.13 with the schedule settings then); 208 x
# 2 L: 10.02 / 22.69 / 8.69. Each chunk costs one more round trip from the 15 m pad ring (2 x 27 s
# at 0.5 m/s, 12 % of a 2.66 L chunk's 7.4 min print), which is why the sequential figure grows; 3 L
# is the finest bound whose schedule stays within 15 % of its lower bound (2 L: 15.3 %). The
# concurrency term's weight is 1.0 because with 156 chunks each ground chunk earns it a third of
# what it did with 52; measured against weight 0 on the same 3 L bound: 10.23 h against 10.37 h with
# one order search, but 10.13 h against 10.11 h with the four below (benchmarks/bench_schedule.py,
# row "plain"), so at this chunk size the term no longer shortens the schedule.
#
#   aerial-print plan --config configs/shelter.yaml --slice --out runs/shelter   # the README figures
mesh: shelter
fleet:
  count: 64
  capacity_l: [8.0]
  pad_radius: 15.0
  safety_margin: 0.2
  arm:
    length_to_nozzle: 0.60  # with the 0.25 m link to the joint: 0.85 m from hub to nozzle (see "The arm" above)
    mass: 0.4
  uav:
    mass: 3.4
    inertia: [0.10, 0.10, 0.165]
    rotor_arm: 0.33
    rotor_radius: 0.225
    max_rotor_rpm: 6250.0
    tank_mass: 0.5
search:
  max_rounds: 300
  max_chunk_volume_l: 3.0
  max_evaluations: 20000    # bounded by work, not seconds: the plan does not depend on the machine's speed
  weight_concurrency: 1.0
  concurrency_scope: ground
schedule:
  mode: parallel
  rotor_clearance: order   # a chunk whose material would rise into a neighbour's rotors prints after it
  print_time: flown        # chunk print times from the timed nozzle reference the UAV flies
  transit_speed: 0.5
  # 64 UAVs for 156 chunks: which UAV takes a chunk changes only its 27 s flights, so a short
  # assignment search (bounded by evaluations, as every search here: results do not depend on the
  # machine's speed). The order search picks the UAVs as it decodes (order_uavs: free) and anneals:
  # the last 8 h print mostly one chunk at a time (the cap, every pair closer than D); a plain descent
  # stalls where the walls' chains must trade places to let the cap start earlier. Moves of at most
  # 10 places, an initial temperature of 100 s (a fifth of a chunk's print), four searches of 3000
  # schedules each, each going on from the best so far: 12 000 schedules, seeded. Moves along the
  # critical chain (order_critical_share) stay off: on the earlier 0.45 m-arm plan they shortened
  # nothing at D and lengthened the schedule at D + 5 cm (benchmarks/results/schedule.txt, history).
  # With the 0.85 m arm, the clearance order and flown print times: 17.03 h parallel, 32.46 h
  # sequential, against a bound of 14.97 h (13.7 %); the schedule runs back to back along a chain of
  # 86 chunks from the first print to the cap's last (benchmarks/results/schedule_gap.txt).
  search_evaluations: 300
  parallel_passes: 300      # the parallel scheme (heaviest compatible set at each event), seeded weights
  order_uavs: free
  order_evaluations: 3000
  order_restarts: 4
  order_temperature_s: 100.0
  order_window: 10

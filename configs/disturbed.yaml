# The disturbed scenario: a 1.4 m/s breeze with Dryden-like gusts, a swinging (passive) arm,
# a falling payload mass, noisy state estimates (mocap-grade: 2 mm, 0.3 deg) and 30 ms motor lag.
scenario:
  name: disturbed
  wind:
    mean: [1.2, 0.8, 0.0]
    gust_model: dryden
    gust_std: [0.6, 0.6, 0.2]
    gust_length_scale: 20.0
    gust_shared: 0.5
    drag_area: 0.08
  noise:
    position_std: 0.002
    velocity_std: 0.01
    attitude_std: 0.005
    angular_velocity_std: 0.01
    arm_angle_std: 0.005
  arm_mode: passive
  payload_mass_falls: true
  motor_time_constant: 0.03

# The disturbed scenario of the baselines (issue #7): a 1.4 m/s breeze with Dryden-like gusts, a
# swinging (passive) arm, a falling payload mass, and 30 ms motor lag; the state is measured exactly.
# configs/noisy.yaml is the same world seen through noisy state estimates.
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
    position_std: 0.0
    velocity_std: 0.0
    attitude_std: 0.0
    angular_velocity_std: 0.0
    arm_angle_std: 0.0
    arm_rate_std: 0.0
    arm_rate_std: 0.0
  arm_mode: passive
  payload_mass_falls: true
  motor_time_constant: 0.03

# The disturbed world (configs/disturbed.yaml) seen through noisy state estimates: white Gaussian
# noise on the state the controller and the agents measure, every controller tick (2 mm, 1 cm/s,
# 0.3 deg, 0.01 rad/s, 0.3 deg on the arm joint, 0.05 rad/s on its rate).
scenario:
  name: noisy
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
    arm_rate_std: 0.05
    arm_rate_std: 0.05
  arm_mode: passive
  payload_mass_falls: true
  motor_time_constant: 0.03

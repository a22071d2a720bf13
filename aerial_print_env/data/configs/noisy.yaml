# The disturbed world (configs/disturbed.yaml) seen through noisy state estimates: white Gaussian
# noise on the state the controller and the agents measure, every controller tick (2 mm, 1 cm/s,
# 0.3 deg, 0.01 rad/s, 0.3 deg on the arm joint, 0.05 rad/s on its rate), and on the force sensor
# (sim.force_sensor, the mean over a policy step): 0.02 m/s^2 white on each 10 ms tick (a MEMS
# accelerometer of 150 ug/sqrt(Hz) read over 10 ms, with rotor vibration; 0.006 m/s^2 on a 10 Hz
# step's mean) and a bias of 0.01 m/s^2 per UAV and episode (1 mg: what in-flight calibration of the
# accelerometer and the thrust model leaves).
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
    acceleration_std: 0.02
    acceleration_bias_std: 0.01
  arm_mode: passive
  payload_mass_falls: true
  motor_time_constant: 0.03

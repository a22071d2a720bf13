scenario:
  name: noise
  wind:
    mean:
    - 0.0
    - 0.0
    - 0.0
    gust_model: none
  noise:
    position_std: 0.002
    velocity_std: 0.01
    attitude_std: 0.005
    angular_velocity_std: 0.01
    arm_angle_std: 0.005
  arm_mode: fleet
  payload_mass_falls: true
  motor_time_constant: 0.0

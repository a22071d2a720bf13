scenario:
  name: motor_lag
  wind:
    mean:
    - 0.0
    - 0.0
    - 0.0
    gust_model: none
  noise:
    position_std: 0.0
    velocity_std: 0.0
    attitude_std: 0.0
    angular_velocity_std: 0.0
    arm_angle_std: 0.0
  arm_mode: fleet
  payload_mass_falls: true
  motor_time_constant: 0.03

# The nominal scenario: calm air, perfect sensing, the fleet's own arm mode, no motor lag.
# Load it with `load_config("configs/nominal.yaml")` or `aerial-print simulate PLAN_DIR --scenario nominal`.
scenario:
  name: nominal
  wind:
    mean: [0.0, 0.0, 0.0]
    gust_model: none
  noise:
    position_std: 0.0
    velocity_std: 0.0
    attitude_std: 0.0
    angular_velocity_std: 0.0
    arm_angle_std: 0.0
    arm_rate_std: 0.0
    arm_rate_std: 0.0
  arm_mode: fleet
  payload_mass_falls: true
  motor_time_constant: 0.0

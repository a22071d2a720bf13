# The windy scenario: the nominal world (the fleet's own arm mode, exact sensing, no motor lag) in a
# 5 m/s breeze with gusts, the shared air on (downwash, rotor drag, the wind load on the arm; the
# defaults of scenario.aero). Mean 5.0 m/s from the south-west, 3 m above ground (a moderate breeze,
# Beaufort 3); gusts from the low-altitude Dryden model of MIL-F-8785C at that height and a 20 ft wind
# of ~5.5 m/s: sigma_w = 0.1 W20 = 0.55 m/s vertical, sigma_u = sigma_v = sigma_w / (0.177 +
# 0.000823 h)^0.4 ~ 1.1 m/s horizontal (h = 10 ft), length scale L_u ~ 20 m; half the gust variance
# shared by the fleet. Compare `aerial-print evaluate --scenario windy` with nominal and disturbed.
scenario:
  name: windy
  wind:
    mean: [4.0, 3.0, 0.0]
    gust_model: dryden
    gust_std: [1.1, 1.1, 0.55]
    gust_length_scale: 20.0
    gust_shared: 0.5
    drag_area: 0.08
  noise:
    position_std: 0.0
    velocity_std: 0.0
    attitude_std: 0.0
    angular_velocity_std: 0.0
    arm_angle_std: 0.0
  aero:
    downwash: true
    rotor_drag: true
    arm_load: true
  arm_mode: fleet
  payload_mass_falls: true
  motor_time_constant: 0.0

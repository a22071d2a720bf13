# The evaluation protocol of baselines/evaluate.py and `aerial-print evaluate`.
# Seeds 1000-1009 are never used in training (training envs: seed, seed+1; periodic evaluation: 10000..).
env_id: AerialPrint-v0
scenarios: [nominal, disturbed, noisy]
seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009]
ki: 4.0                     # integral gain of se3_integral (flight.ki), 1/s^3 per kg
workers: 2
env_kwargs:
  overrides:
    # 10 s windows of the G-code from a random extrusion segment, every controller in one world: the
    # shipped policy's (10 Hz steps, its residual scales, the 1 s commanded-referenced nozzle-error
    # filter that se3_dob reads). A policy passed with --policy brings the settings saved with it
    # (<policy>.residual.json), which then hold for every controller.
    env: {start: segment, max_episode_s: 10.0, policy_rate_hz: 10.0, residual_acceleration: 0.1,
          residual_position: 0.008, error_filter_s: 1.0, error_filter_reference: commanded}

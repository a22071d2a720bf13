# The evaluation protocol of baselines/evaluate.py and `aerial-print evaluate`.
# Seeds 1000-1009 are never used in training (training envs: seed, seed+1; periodic evaluation: 10000..).
env_id: AerialPrint-v0
scenarios: [nominal, disturbed]
seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009]
ki: 4.0                     # integral gain of se3_integral (flight.ki), 1/s^3 per kg
workers: 2
env_kwargs:
  overrides:
    # the residual scales the shipped policy was trained with (no effect on the classical controllers)
    env: {start: segment, max_episode_s: 10.0, residual_position: 0.008, residual_acceleration: 0.2}

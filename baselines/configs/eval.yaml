# The evaluation protocol of baselines/evaluate.py and `aerial-print evaluate`.
# Seeds 1000-1009 are never used in training (training envs: seed, seed+1; periodic evaluation: 10000..).
env_id: AerialPrint-v0
scenarios: [nominal, disturbed, noisy]
seeds: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009]
ki: 4.0                     # integral gain of se3_integral (flight.ki), 1/s^3 per kg
workers: 2
env_kwargs:
  overrides:
    # 10 s windows of the G-code from a random extrusion segment. A policy's env also gets the settings
    # saved with it (<policy>.residual.json: residual scales, memory fields of the observation);
    # neither changes the classical controllers' rollouts.
    env: {start: segment, max_episode_s: 10.0}

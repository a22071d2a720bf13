# Residual SAC on AerialPrint-v0, disturbed scenario (the off-policy option).
algo: sac
seed: 0
total_timesteps: 1000000     # an upper bound: the time limit ends the run first on 2 cores
time_limit_s: 1800
env_id: AerialPrint-v0
scenario: disturbed
env_kwargs:
  overrides:
    # the episodes, policy rate, residual scales, observation memory, reward and wind of ppo.yaml
    env: {start: segment, max_episode_s: 5.0, policy_rate_hz: 10.0, residual_position: 0.008,
          residual_acceleration: 0.1, error_filter_s: 1.0, error_filter_reference: commanded,
          observe_previous_action: true, reward_progress: 0.1}
    scenario: {wind: {random_heading: true, mean_scale: [0.0, 1.5]}}
n_envs: 2
vec_env: subproc
net_arch: [64, 64]
activation: relu
normalize_obs: true
normalize_reward: false
clip_obs: 10.0
eval_freq: 50000
n_eval_episodes: 2
eval_seed: 10000
checkpoint_freq: 50000
target_freq: 10000          # RMS vs plain SE(3) on held-out seeds 20000..20003 -> target.csv
tensorboard: true
torch_threads: 1
device: cpu
sac:
  learning_rate: 3.0e-4
  buffer_size: 200000
  learning_starts: 2000
  batch_size: 256
  tau: 0.005
  gamma: 0.9                  # 1 s horizon at 10 Hz, as ppo.yaml
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto_0.1
  log_std_init: -2.0          # the actor's initial log std (with zero_init_mean)
  zero_init_mean: true        # start at the classical controller, not at a random residual

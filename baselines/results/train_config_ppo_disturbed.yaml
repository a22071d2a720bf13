algo: ppo
seed: 0
total_timesteps: 2000000
time_limit_s: 1680.0
env_id: AerialPrint-v0
scenario: disturbed
env_kwargs:
  overrides:
    env:
      start: segment
      max_episode_s: 5.0
      policy_rate_hz: 10.0
      residual_position: 0.008
      residual_acceleration: 0.1
      error_filter_s: 1.0
      error_filter_reference: commanded
      observe_previous_action: true
      reward_progress: 0.1
    scenario:
      wind:
        random_heading: true
        mean_scale:
        - 0.0
        - 1.5
multi_agent: false
n_envs: 2
vec_env: subproc
net_arch:
- 64
- 64
activation: tanh
normalize_obs: true
normalize_reward: true
clip_obs: 10.0
eval_freq: 20000
n_eval_episodes: 2
eval_seed: 10000
checkpoint_freq: 10000
target_freq: 10000
target_seeds:
- 20000
- 20001
- 20002
- 20003
target_goal: 0.8
tensorboard: true
torch_threads: 1
device: cpu
verbose: 0
ppo:
  learning_rate: 0.0003
  n_steps: 512
  batch_size: 128
  n_epochs: 10
  gamma: 0.9
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  log_std_init: -1.2
  target_kl: 0.03
  zero_init_mean: true
sac:
  learning_rate: 0.0003
  buffer_size: 200000
  learning_starts: 1000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto_0.1
  log_std_init: -3.0
  zero_init_mean: false

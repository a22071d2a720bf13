# Residual SAC on AerialPrint-v0, disturbed scenario (the off-policy option).
algo: sac
seed: 0
total_timesteps: 100000
time_limit_s: 1800
env_id: AerialPrint-v0
scenario: disturbed
env_kwargs:
  overrides:
    env: {start: segment, max_episode_s: 10.0}
n_envs: 2
vec_env: subproc
net_arch: [128, 128]
activation: relu
normalize_obs: true
normalize_reward: false
clip_obs: 10.0
eval_freq: 20000
n_eval_episodes: 4
eval_seed: 10000
checkpoint_freq: 50000
target_freq: 20000          # RMS vs plain SE(3) on held-out seeds 20000..20003 -> target.csv
tensorboard: true
torch_threads: 1
device: cpu
sac:
  learning_rate: 3.0e-4
  buffer_size: 200000
  learning_starts: 2000
  batch_size: 256
  tau: 0.005
  gamma: 0.98
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto_0.1
  log_std_init: -3.0

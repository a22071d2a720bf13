# Residual PPO on AerialPrint-v0, disturbed scenario: the run behind the shipped policy.
# Every hyperparameter is here; change one with --set KEY=VALUE.
algo: ppo
seed: 0
total_timesteps: 2000000     # an upper bound: the time limit ends the run first on 2 cores
time_limit_s: 1800          # the 30-minute budget on a 2-core machine
env_id: AerialPrint-v0
scenario: disturbed
env_kwargs:
  overrides:
    env: {start: segment, max_episode_s: 5.0}   # short, varied episodes; evaluation uses 10 s windows
n_envs: 2                   # one SubprocVecEnv worker per core
vec_env: subproc
net_arch: [64, 64]
activation: tanh
normalize_obs: true
normalize_reward: true
clip_obs: 10.0
eval_freq: 50000
n_eval_episodes: 2
eval_seed: 10000            # periodic-evaluation seeds: 10000.. (evaluate.py uses 1000..1009)
checkpoint_freq: 50000
target_freq: 25000          # RMS vs plain SE(3) on held-out seeds 20000..20003 -> target.csv
tensorboard: true
torch_threads: 1
device: cpu
ppo:
  learning_rate: 2.0e-4
  n_steps: 256
  batch_size: 128
  n_epochs: 10
  gamma: 0.97
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  log_std_init: -2.0          # small exploration: a 2 mm / 0.27 m/s^2 residual jitter
  target_kl: 0.0

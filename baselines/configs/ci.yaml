# A tiny run for CI and smoke tests: a few hundred steps, one process, no TensorBoard.
algo: ppo
seed: 0
total_timesteps: 256
time_limit_s: 120
n_envs: 1
vec_env: dummy
net_arch: [32, 32]
eval_freq: 128
n_eval_episodes: 1
checkpoint_freq: 0
tensorboard: false
env_kwargs:
  overrides:
    env: {start: segment, max_episode_s: 2.0}
ppo:
  n_steps: 128
  batch_size: 64
  n_epochs: 2

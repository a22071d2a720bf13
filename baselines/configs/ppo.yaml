# Residual PPO on AerialPrint-v0, disturbed scenario: the run behind the shipped policy.
# Every hyperparameter is here; change one with --set KEY=VALUE.
algo: ppo
seed: 0
total_timesteps: 2000000     # an upper bound: the time limit ends the run first on 2 cores
time_limit_s: 1260          # 21 min: within the 30-minute budget on a 2-core machine
env_id: AerialPrint-v0
scenario: disturbed
env_kwargs:
  overrides:
    # short, varied episodes (evaluation uses 10 s windows); a finer residual than the env default
    # (8 mm and 0.2 m/s^2 at |a| = 1 instead of 20 mm and 2 m/s^2): an acceleration residual a shifts
    # the nozzle by about a / kx, so its scale is kept small; the same scales are in eval.yaml
    env: {start: segment, max_episode_s: 5.0, residual_position: 0.008, residual_acceleration: 0.2}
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
checkpoint_freq: 25000      # aligned with target_freq: pick a checkpoint by its held-out check
target_freq: 25000          # RMS vs plain SE(3) on held-out seeds 20000..20003 -> target.csv
tensorboard: true
torch_threads: 1
device: cpu
ppo:
  learning_rate: 3.0e-5       # small steps: PPO's mean otherwise random-walks on these noisy returns
  n_steps: 1024               # 2048 samples per update: a less noisy gradient
  batch_size: 256
  n_epochs: 4
  gamma: 0.95
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  log_std_init: -1.5          # std 0.22: about 1.8 mm / 0.045 m/s^2 of residual jitter
  target_kl: 0.005           # stop an update early past this KL: no drift of the mean on noisy returns
  zero_init_mean: true       # start exactly at the classical controller (zero residual)

# Residual PPO for a generalist policy (issue #14): NOT YET TRAINED, no figure comes from it yet.
# Over randomised worlds: each episode draws nominal (rigid arm, calm), noisy (sensor noise) or
# disturbed (passive arm, motor lag, gusts, payload falling), the mean wind turned to a random
# heading and scaled by 0 to 2 (calm to twice disturbed's); on the observer base, so a zero action
# flies se3_dob and the policy learns a correction of the best classical controller; the residual
# low-pass filtered (0.2 s) and its changes penalised, against chatter. One batched world flies one
# scenario, so the mix is spread over batched workers: 3 processes (one per scenario) of 16 lanes,
# 48 envs in all (training/batched.py: worker_kwargs).
algo: ppo
seed: 0
total_timesteps: 2000000     # an upper bound: the time limit ends the run first on 2 cores
time_limit_s: 1680          # 28 min of learning; the issue asks for the target within 10 minutes on 2 cores
env_id: AerialPrint-v0
scenario: disturbed
env_kwargs:
  overrides:
    # short, varied episodes (evaluation uses 10 s windows) at a 10 Hz policy rate (an action is held
    # for 5 controller ticks, so its effect on the beads shows within a few steps); a fine residual
    # (8 mm and 0.1 m/s^2 at |a| = 1): an acceleration residual a shifts the nozzle by about a / kx,
    # and tilts the body (and the nozzle 0.45 m below it) by a / g, so it is kept small. Memory in the
    # observation: the nozzle error low-pass filtered over 1 s and measured from where the residual
    # sent the nozzle (the wind's bias, which one snapshot does not show, whatever the policy already
    # corrects) and the previous action. The reward weighs the deviation against a tenth of the
    # progress term, which the residual barely changes. Saved with the policy.
    env: {start: segment, max_episode_s: 5.0, policy_rate_hz: 10.0, residual_position: 0.008,
          residual_acceleration: 0.1, error_filter_s: 1.0, error_filter_reference: setpoint,
          observe_previous_action: true, observe_disturbance: true, reward_progress: 0.1,
          scenarios: [nominal, noisy, disturbed], residual_base: force_observer, residual_filter_s: 0.2,
          reward_action_rate: 0.1}
    # the mean wind turned to a random heading and scaled by 0 to 2 per episode (gusts, arm, payload
    # and motor lag as in disturbed): the policy must read the wind from its observation, not learn
    # disturbed's one wind by heart, and so leaves calm air alone
    scenario: {wind: {random_heading: true, mean_scale: [0.0, 2.0]}}
batched: 16                 # lanes per batched worker (one MuJoCo world each)
batched_procs: 3            # one worker per scenario of env.scenarios
target_scenario: disturbed  # the target check flies disturbed, against the zero residual (se3_dob here)
net_arch: [64, 64]
activation: tanh
normalize_obs: true
normalize_reward: true
clip_obs: 10.0
eval_freq: 20000            # steps (all envs), as the other frequencies
n_eval_episodes: 2
eval_seed: 10000            # periodic-evaluation seeds: 10000.. (evaluate.py uses 1000..1009)
checkpoint_freq: 10000      # aligned with target_freq: pick a checkpoint by its held-out check
target_freq: 10000          # RMS vs plain SE(3) on held-out seeds 20000..20003 -> target.csv
tensorboard: true
torch_threads: 1
device: cpu
ppo:
  learning_rate: 3.0e-4
  n_steps: 64                # 3072 samples per update (48 envs)
  batch_size: 256
  n_epochs: 10
  gamma: 0.9                 # 1 s horizon: a residual's effect on the beads shows within tenths of a second
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  log_std_init: -1.2          # std 0.30: about 2.4 mm / 0.03 m/s^2 of residual jitter
  target_kl: 0.03             # stop an update early past this KL: no drift of the mean on noisy returns
  zero_init_mean: true        # start exactly at the classical controller (zero residual)

# Residual PPO for the generalist policy (issue #14), the shipped one's recipe (seed 0; seeds 1 and
# 2 for the spread). Over randomised worlds: each episode draws nominal (rigid arm, calm), noisy
# (sensor noise) or disturbed (passive arm, motor lag, gusts, payload falling), the mean wind turned
# to a random heading and scaled by 0 to 2 (calm to twice disturbed's); on the force-observer base,
# so a zero action flies se3_fob (the best classical controller: se3_dob plus the observed external
# force fed forward) and the policy learns a correction of it; the residual low-pass filtered
# (0.2 s) and its changes penalised, against chatter. One batched world flies one scenario, so the
# mix is spread over batched workers: 3 processes (one per scenario) of 16 lanes, 48 envs in all
# (training/batched.py: worker_kwargs). The checkpoint with the lowest held-out target check
# (target.csv, seeds 20000-20003) is the policy; evaluate.py's seeds 1000-1009 never pick it.
algo: ppo
seed: 0
total_timesteps: 300000      # about 10 min on one core; the held-out checks pick the checkpoint
time_limit_s: 0             # no wall-clock cap: a seeded run is the same on any machine
env_id: AerialPrint-v0
scenario: disturbed
env_kwargs:
  overrides:
    # short, varied episodes (evaluation uses 10 s windows) at a 10 Hz policy rate (an action is held
    # for 5 controller ticks, so its effect on the beads shows within a few steps); a fine residual
    # (8 mm and 0.1 m/s^2 at |a| = 1): an acceleration residual a shifts the nozzle by about a / kx,
    # and tilts the body (and the nozzle 0.45 m below it) by a / g, so it is kept small. Memory in the
    # observation: the nozzle error low-pass filtered over 1 s and measured from where the residual
    # sent the nozzle's setpoint (the wind's bias, which one snapshot does not show, whatever the
    # policy already corrects), the previous action and the last tick's external force per kg
    # (sim.force_sensor). The reward weighs the deviation against a tenth of the progress term,
    # which the residual barely changes. Saved with the policy. The batched worlds keep a site per
    # rotor (batch_rotor_wrench: sites), as when this recipe's committed runs were trained: they
    # reproduce bit for bit (the default, collective, is the same wrench rounded differently, and faster).
    env: {start: segment, max_episode_s: 5.0, policy_rate_hz: 10.0, residual_position: 0.008,
          residual_acceleration: 0.1, error_filter_s: 1.0, error_filter_reference: setpoint,
          observe_previous_action: true, observe_disturbance: true, reward_progress: 0.1,
          scenarios: [nominal, noisy, disturbed], residual_base: force_observer, residual_filter_s: 0.2,
          reward_action_rate: 0.1,
          batch_rotor_wrench: sites}
    # the mean wind turned to a random heading and scaled by 0 to 2 per episode (gusts, arm, payload
    # and motor lag as in disturbed): the policy must read the wind from its observation, not learn
    # disturbed's one wind by heart, and so leaves calm air alone
    scenario: {wind: {random_heading: true, mean_scale: [0.0, 2.0]}}
batched: 16                 # lanes per batched worker (one MuJoCo world each)
batched_procs: 3            # one worker per scenario of env.scenarios
target_scenario: disturbed  # the target check flies disturbed, against the zero residual (se3_fob here)
# the target of benchmarks/bench_training.py: 3 % below the base, the best classical controller, on the
# held-out check with no coverage lost (beyond the checks' scatter of about 2 %, which a policy still at
# the base crosses by chance; the issue's 20 % lies beyond the disturbance ceiling,
# baselines/results/disturbance_ceiling.md). It only reports: training does not stop at it
target_goal: 0.97
net_arch: [64, 64]
activation: tanh
normalize_obs: true
normalize_reward: true
clip_obs: 10.0
eval_freq: 0                # the held-out target checks below are the run's evaluation
n_eval_episodes: 2
eval_seed: 10000            # periodic-evaluation seeds: 10000.. (evaluate.py uses 1000..1009)
checkpoint_freq: 15360      # = target_freq (a multiple of the 48 envs): every check has its checkpoint
target_freq: 15360          # RMS vs the base (se3_fob) on held-out seeds 20000..20003 -> target.csv
tensorboard: true
torch_threads: 1
device: cpu
ppo:
  learning_rate: 1.0e-4
  n_steps: 64                # 3072 samples per update (48 envs)
  batch_size: 256
  n_epochs: 10
  gamma: 0.9                 # 1 s horizon: a residual's effect on the beads shows within tenths of a second
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  log_std_init: -2.0          # std 0.14: about 1.1 mm / 0.014 m/s^2 of residual jitter
  target_kl: 0.01             # stop an update early past this KL: no drift of the mean on noisy returns
  zero_init_mean: true        # start exactly at the classical controller (zero residual)

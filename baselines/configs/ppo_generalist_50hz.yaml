# A trial of the generalist recipe (ppo_generalist.yaml) at a 50 Hz policy rate, kept with its
# result (baselines/results/generalist_trials/README.md): at 50 Hz the zero residual, se3_fob, is
# 8 % better than at 10 Hz (its force feed-forward five times fresher), but the learned residual
# moved away from it (1.06 to 1.30 of it on the held-out checks over 900k steps). Changed from
# the shipped recipe: policy_rate_hz 50, gamma 0.98 (the same 1 s horizon), n_steps 128 and
# batch_size 512 (the same simulated time per update), reward_action_rate 0.3, 900k steps, checks
# every 49152 steps. Not the shipped policy's recipe.
algo: ppo
seed: 0
total_timesteps: 900000      # the held-out checks pick the checkpoint
time_limit_s: 0             # no wall-clock cap: a seeded run is the same on any machine
env_id: AerialPrint-v0
scenario: disturbed
env_kwargs:
  overrides:
    # short, varied episodes (evaluation uses 10 s windows) at a 50 Hz policy rate (an action is held
    # for one controller tick); a fine residual
    # (8 mm and 0.1 m/s^2 at |a| = 1): an acceleration residual a shifts the nozzle by about a / kx,
    # and tilts the body (and the nozzle 0.45 m below it) by a / g, so it is kept small. Memory in the
    # observation: the nozzle error low-pass filtered over 1 s and measured from where the residual
    # sent the nozzle's setpoint (the wind's bias, which one snapshot does not show, whatever the
    # policy already corrects), the previous action and the last tick's external force per kg
    # (sim.force_sensor). The reward weighs the deviation against a tenth of the progress term,
    # which the residual barely changes. Saved with the policy. The batched worlds keep a site per
    # rotor (batch_rotor_wrench: sites), as when this recipe's committed runs were trained: they
    # reproduce bit for bit (the default, collective, is the same wrench rounded differently, and faster).
    env: {start: segment, max_episode_s: 5.0, policy_rate_hz: 50.0, residual_position: 0.008,
          residual_acceleration: 0.1, error_filter_s: 1.0, error_filter_reference: setpoint,
          observe_previous_action: true, observe_disturbance: true, reward_progress: 0.1,
          scenarios: [nominal, noisy, disturbed], residual_base: force_observer, residual_filter_s: 0.2,
          reward_action_rate: 0.3,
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
checkpoint_freq: 49152      # = target_freq (8 updates of 48 x 128): every check has its checkpoint
target_freq: 49152          # RMS vs the base (se3_fob) on held-out seeds 20000..20003 -> target.csv
tensorboard: true
torch_threads: 1
device: cpu
ppo:
  learning_rate: 1.0e-4
  n_steps: 128               # 6144 samples per update (48 envs), 2.56 s per env
  batch_size: 512
  n_epochs: 10
  gamma: 0.98                # 1 s horizon at 50 Hz: a residual's effect on the beads shows within tenths of a second
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  log_std_init: -2.0          # std 0.14: about 1.1 mm / 0.014 m/s^2 of residual jitter
  target_kl: 0.01             # stop an update early past this KL: no drift of the mean on noisy returns
  zero_init_mean: true        # start exactly at the classical controller (zero residual)

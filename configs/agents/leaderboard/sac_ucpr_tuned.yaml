# The leaderboard's tuned config (docs/results/learners.md): the best trial of the sweep
# 'sac-v0-lb', written by `ucpr tune --report` and copied here unchanged below this line.
# Best trial 2 of study 'sac-v0-lb' (ucpr tune): validation rms_error_m = 0.00117742 after 150000 steps per trial.
# Base config: sac_ucpr.yaml; search space: sac_ucpr.yaml.
# Train it: ucpr train --env UCPR-v0 --algo sac --config THIS_FILE
UCPR-v0:
  framework: sbx
  n_timesteps: 1000000
  policy: MlpPolicy
  n_envs: 16
  normalize:
    norm_obs: true
    norm_reward: false
  learning_rate: 0.0019002125133394127
  buffer_size: 1000000
  learning_starts: 2000
  batch_size: 256
  tau: 0.02171582032289128
  gamma: 0.9527693183595721
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  target_entropy: -3.9675679063726434
  policy_kwargs:
    net_arch:
    - 256
    - 256
    log_std_init: -2.287841251323125

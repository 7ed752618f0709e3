# The leaderboard's tuned config (docs/results/learners.md): the best trial of the sweep
# 'tqc-v0-lb', written by `ucpr tune --report` and copied here unchanged below this line.
# Best trial 3 of study 'tqc-v0-lb' (ucpr tune): validation rms_error_m = 0.000670844 after 150000 steps per trial.
# Base config: tqc_ucpr.yaml; search space: tqc_ucpr.yaml.
# Train it: ucpr train --env UCPR-v0 --algo tqc --config THIS_FILE
UCPR-v0:
  framework: sbx
  n_timesteps: 1000000
  policy: MlpPolicy
  n_envs: 16
  normalize:
    norm_obs: true
    norm_reward: false
  learning_rate: 0.0023268270515099925
  buffer_size: 1000000
  learning_starts: 2000
  batch_size: 128
  tau: 0.010620566209055042
  gamma: 0.949490444431031
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  top_quantiles_to_drop_per_net: 2
  target_entropy: -4.365137795407545
  policy_kwargs:
    net_arch:
    - 128
    - 128
    log_std_init: -1.905142290544064

# The leaderboard's tuned config (docs/results/learners.md): the best trial of the sweep
# 'tqc-masts-v1-lb', written by `ucpr tune --report` and copied here unchanged below this line.
# Best trial 5 of study 'tqc-masts-v1-lb' (ucpr tune): validation episode_return = -108.945 after 30000 steps per trial.
# Base config: tqc_masts_v1.yaml; search space: tqc_masts_v1.yaml.
# Train it: ucpr train --env UCPR-Masts-v1 --algo tqc --config THIS_FILE
UCPR-Masts-v1:
  framework: sbx
  n_timesteps: 200000
  policy: MlpPolicy
  n_envs: 16
  normalize:
    norm_obs: true
    norm_reward: false
  learning_rate: 0.001010606732310992
  buffer_size: 1000000
  learning_starts: 1000
  batch_size: 256
  tau: 0.02709383604032223
  gamma: 0.9136543288126139
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  top_quantiles_to_drop_per_net: 2
  policy_kwargs:
    net_arch:
    - 256
    - 256
    log_std_init: -1.5145167396045183

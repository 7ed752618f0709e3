# The leaderboard's tuned config (docs/results/learners.md): the best trial of the sweep
# 'sac-masts-v1-lb', written by `ucpr tune --report` and copied here unchanged below this line.
# Best trial 5 of study 'sac-masts-v1-lb' (ucpr tune): validation episode_return = -103.384 after 30000 steps per trial.
# Base config: sac_masts_v1.yaml; search space: sac_masts_v1.yaml.
# Train it: ucpr train --env UCPR-Masts-v1 --algo sac --config THIS_FILE
UCPR-Masts-v1:
  framework: sbx
  n_timesteps: 200000
  policy: MlpPolicy
  n_envs: 16
  normalize:
    norm_obs: true
    norm_reward: false
  learning_rate: 0.0005521471975035811
  buffer_size: 1000000
  learning_starts: 1000
  batch_size: 128
  tau: 0.030008390795549515
  gamma: 0.9444226768895793
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs:
    net_arch:
    - 256
    - 256
    log_std_init: -1.7874911612371245

# TQC (SBX) residual on the calibrating cascade with an 8-frame observation history, UCPR-v0 on
# the batched backend: the off-policy learner with history. The learner's settings are the
# leaderboard's tuned TQC (configs/agents/leaderboard/tqc_ucpr_tuned.yaml) but for the
# residual's small initial std (log_std_init -3, as the PPO residuals: the residual starts at
# its base and its exploration noise is tension ripple) and the history.
#   ucpr train --env UCPR-v0 --algo tqc --config configs/agents/tqc_ucpr_residual_history.yaml
# Measured: docs/results/learners.md ("Pilots of a deployable UCPR-v0 learner").
UCPR-v0:
  framework: sbx
  n_timesteps: 600000
  residual_on: calibrating_cascade
  frame_stack: 8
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
    log_std_init: -3.0

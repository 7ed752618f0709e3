# Search space of `ucpr tune --env UCPR-v0 --algo sac` (the shipped default; schema in
# ucpr_gym/training/tune/space.py). Each trial overrides the base agents.train config with the
# sampled values and trains it on the batched backend with -n steps, from training seeds
# 0…n_envs−1.
base: ../agents/sac_ucpr.yaml
# Minimise the RMS tracking error on the validation seeds 5000–5004 (an episode that ends early
# counts as the env's termination error, max_error_m). The held-out evaluation seeds of
# `ucpr evaluate` (10000+) are never seen while tuning.
objective: rms_error_m
validation: {seed: 5000, episodes: 5, evaluations: 4}
params:
  learning_rate: {distribution: float, low: 3.0e-5, high: 3.0e-3, log: true}
  batch_size: {distribution: categorical, choices: [64, 128, 256, 512]}
  learning_starts: {distribution: categorical, choices: [500, 2000, 5000]}
  tau: {distribution: float, low: 0.002, high: 0.05, log: true}
  gamma: {distribution: float, low: 0.9, high: 0.995}
  train_freq: {distribution: categorical, choices: [1, 4, 8]}
  gradient_steps: {distribution: categorical, choices: [1, 2]}
  policy_kwargs.log_std_init: {distribution: float, low: -4.0, high: -1.0}
  policy_kwargs.net_arch: {distribution: categorical, choices: [[64, 64], [128, 128], [256, 256]]}
  # reward weights (tracking stays 1: the scale the others are relative to)
  env_kwargs.reward_weights.tension_margin: {distribution: float, low: 0.0, high: 2.0}
  env_kwargs.reward_weights.tension_smoothness: {distribution: float, low: 0.0, high: 0.2}
  env_kwargs.reward_weights.action_smoothness: {distribution: float, low: 0.0, high: 0.5}

# The leaderboard's PPO sweep on UCPR-v0 (docs/results/leaderboard.md): 32 trials of 200,000
# steps each, no pruning, two workers sharing one PostgreSQL study:
#   ucpr tune --env UCPR-v0 --algo ppo --space configs/tune/leaderboard/ppo_ucpr.yaml --n-trials 32 \
#       -n 200000 --pruner none --storage postgresql://USER@HOST/DB --study-name ppo-v0-200k -f wK
# The base is the demo config (16 robots x 512 steps: every rollout covers a whole episode).
# Each trial trains from seeds 0...n_envs-1 and is scored on the validation seeds 5000-5009
# (10 episodes, the mean of the last of 4 evaluations); the held-out seeds 10000+ of the
# leaderboard are never seen. The winner is retrained at the leaderboard budget (1M steps) on
# 5 fresh training seeds.
base: ../../agents/ppo_ucpr_demo.yaml
objective: rms_error_m
validation: {seed: 5000, episodes: 10, evaluations: 4}
params:
  learning_rate: {distribution: float, low: 3.0e-5, high: 3.0e-3, log: true}
  n_envs: {distribution: categorical, choices: [8, 16, 32]}
  n_steps: {distribution: categorical, choices: [256, 512, 1024]}
  batch_size: {distribution: categorical, choices: [128, 256, 512]}
  n_epochs: {distribution: int, low: 3, high: 20}
  gamma: {distribution: float, low: 0.9, high: 0.995}
  gae_lambda: {distribution: float, low: 0.8, high: 0.99}
  clip_range: {distribution: float, low: 0.1, high: 0.4}
  policy_kwargs.log_std_init: {distribution: float, low: -4.0, high: -1.0}
  policy_kwargs.net_arch: {distribution: categorical, choices: [[64, 64], [128, 128], [256, 256]]}
  env_kwargs.reward_weights.tension_margin: {distribution: float, low: 0.0, high: 2.0}
  env_kwargs.reward_weights.tension_smoothness: {distribution: float, low: 0.0, high: 0.2}
  env_kwargs.reward_weights.action_smoothness: {distribution: float, low: 0.0, high: 0.5}

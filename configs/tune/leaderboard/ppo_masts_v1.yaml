# The leaderboard's PPO sweep on UCPR-Masts-v1 (docs/results/leaderboard.md): 12 trials of 50,000
# decisions, no pruning, two workers sharing one study:
#   ucpr tune --env UCPR-Masts-v1 --algo ppo --space configs/tune/leaderboard/ppo_masts_v1.yaml \
#       --n-trials 12 -n 50000 --pruner none --storage postgresql://USER@HOST/DB \
#       --study-name ppo-masts-v1-lb -f wK
# Trials train on the train split; ucpr tune scores their mean return (success is 0 early on and
# cannot rank trials) on the validation split (50 layouts,
# the last of two evaluations); the test split of the leaderboard is never seen. The winner is
# retrained at the leaderboard budget (100,000 decisions) on 5 fresh training seeds.
base: ../../agents/leaderboard/ppo_masts_v1.yaml
objective: episode_return
validation: {seed: 5000, episodes: 50, evaluations: 2}
params:
  learning_rate: {distribution: float, low: 3.0e-5, high: 3.0e-3, log: true}
  n_steps: {distribution: categorical, choices: [64, 128, 256]}
  batch_size: {distribution: categorical, choices: [128, 256, 512]}
  n_epochs: {distribution: int, low: 3, high: 20}
  gamma: {distribution: float, low: 0.9, high: 0.995}
  gae_lambda: {distribution: float, low: 0.8, high: 0.99}
  clip_range: {distribution: float, low: 0.1, high: 0.4}
  ent_coef: {distribution: float, low: 1.0e-6, high: 1.0e-2, log: true}
  policy_kwargs.log_std_init: {distribution: float, low: -2.5, high: 0.0}
  policy_kwargs.net_arch: {distribution: categorical, choices: [[64, 64], [256, 256]]}

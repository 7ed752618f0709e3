# The leaderboard's TQC (SBX) sweep on UCPR-Masts-v1 (docs/results/leaderboard.md): 6 trials of
# 30,000 decisions, no pruning, two workers sharing one study:
#   ucpr tune --env UCPR-Masts-v1 --algo tqc --space configs/tune/leaderboard/tqc_masts_v1.yaml \
#       --n-trials 6 -n 30000 --pruner none --storage postgresql://USER@HOST/DB \
#       --study-name tqc-masts-v1-lb -f wK
# Trials train on the train split; ucpr tune scores their mean return (success is 0 early on and
# cannot rank trials) on the validation split (50 layouts,
# the last of two evaluations); the test split is never seen. The winner is retrained at the
# leaderboard budget (100,000 decisions) on 5 fresh training seeds.
base: ../../agents/leaderboard/tqc_masts_v1.yaml
objective: episode_return
validation: {seed: 5000, episodes: 50, evaluations: 2}
params:
  learning_rate: {distribution: float, low: 1.0e-4, high: 3.0e-3, log: true}
  batch_size: {distribution: categorical, choices: [128, 256, 512]}
  tau: {distribution: float, low: 0.002, high: 0.05, log: true}
  gamma: {distribution: float, low: 0.9, high: 0.99}
  learning_starts: {distribution: categorical, choices: [1000, 5000]}
  policy_kwargs.log_std_init: {distribution: float, low: -3.0, high: -0.5}

# The leaderboard's TQC (SBX) sweep on UCPR-v0 (docs/results/leaderboard.md): 12 trials of 150,000
# steps, no pruning, two workers sharing one study:
#   ucpr tune --env UCPR-v0 --algo tqc --space configs/tune/leaderboard/tqc_ucpr.yaml --n-trials 12 \
#       -n 150000 --pruner none --storage postgresql://USER@HOST/DB --study-name tqc-v0-lb -f wK
# Trials train from seeds 0-15 and are scored on the validation seeds 5000-5009 (the last of two
# evaluations); the leaderboard's held-out seeds 10000+ are never seen. The winner is retrained at
# the leaderboard budget (1M steps) on 5 fresh training seeds.
base: ../../agents/leaderboard/tqc_ucpr.yaml
objective: rms_error_m
validation: {seed: 5000, episodes: 10, evaluations: 2}
params:
  learning_rate: {distribution: float, low: 1.0e-4, high: 3.0e-3, log: true}
  batch_size: {distribution: categorical, choices: [128, 256, 512]}
  tau: {distribution: float, low: 0.002, high: 0.05, log: true}
  gamma: {distribution: float, low: 0.9, high: 0.995}
  learning_starts: {distribution: categorical, choices: [2000, 10000, 30000]}
  target_entropy: {distribution: float, low: -12.0, high: -3.0}
  policy_kwargs.log_std_init: {distribution: float, low: -4.0, high: -1.0}
  policy_kwargs.net_arch: {distribution: categorical, choices: [[128, 128], [256, 256]]}

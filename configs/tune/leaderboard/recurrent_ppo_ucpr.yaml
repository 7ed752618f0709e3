# The leaderboard's RecurrentPPO sweep on UCPR-v0 (docs/results/leaderboard.md): 8 trials of
# 150,000 steps, no pruning, two workers sharing one study:
#   ucpr tune --env UCPR-v0 --algo recurrent_ppo --space configs/tune/leaderboard/recurrent_ppo_ucpr.yaml \
#       --n-trials 8 -n 150000 --pruner none --storage postgresql://USER@HOST/DB \
#       --study-name recurrent_ppo-v0-lb -f wK
# The space of configs/tune/recurrent_ppo_ucpr.yaml, scored on 10 validation seeds (5000-5009, the
# last of two evaluations); the held-out seeds 10000+ are never seen. The winner is retrained at
# the leaderboard budget (1M steps) on 5 fresh training seeds.
base: ../../agents/recurrent_ppo_ucpr.yaml
objective: rms_error_m
validation: {seed: 5000, episodes: 10, evaluations: 2}
params:
  learning_rate: {distribution: float, low: 3.0e-5, high: 3.0e-3, log: true}
  n_steps: {distribution: categorical, choices: [128, 256, 512]}
  # RecurrentPPO's minibatch costs about its longest sequence: few, large ones (8192: a whole
  # rollout of 16 robots x 512 steps; a batch larger than the rollout is the whole rollout)
  batch_size: {distribution: categorical, choices: [2048, 4096, 8192]}
  n_epochs: {distribution: int, low: 3, high: 20}
  gamma: {distribution: float, low: 0.9, high: 0.995}
  gae_lambda: {distribution: float, low: 0.8, high: 0.99}
  clip_range: {distribution: float, low: 0.1, high: 0.4}
  policy_kwargs.log_std_init: {distribution: float, low: -4.0, high: -1.0}
  policy_kwargs.lstm_hidden_size: {distribution: categorical, choices: [32, 64, 128]}

# The leaderboard's RecurrentPPO sweep on UCPR-Masts-v1 (docs/results/leaderboard.md): 8 trials of
# 30,000 decisions, no pruning, two workers sharing one study:
#   ucpr tune --env UCPR-Masts-v1 --algo recurrent_ppo \
#       --space configs/tune/leaderboard/recurrent_ppo_masts_v1.yaml --n-trials 8 -n 30000 \
#       --pruner none --storage postgresql://USER@HOST/DB --study-name recurrent_ppo-masts-v1-lb -f wK
# The space of configs/tune/recurrent_ppo_masts_v1.yaml with the initial std and learning-rate
# ranges of the PPO sweep (learning from scratch, not fine-tuning a clone); trials train on the train split and are
# scored by their mean return (success is 0 early on and cannot rank trials) on the validation
# split (50 layouts, the last of two evaluations); the test split is never seen. The winner is
# retrained at the leaderboard budget (100,000 decisions) on 5 fresh training seeds.
base: ../../agents/recurrent_ppo_masts_v1.yaml
objective: episode_return
validation: {seed: 5000, episodes: 50, evaluations: 2}
params:
  learning_rate: {distribution: float, low: 3.0e-5, high: 3.0e-3, log: true}
  n_steps: {distribution: categorical, choices: [64, 128, 256]}
  batch_size: {distribution: categorical, choices: [256, 512, 1024]}
  n_epochs: {distribution: int, low: 3, high: 20}
  gamma: {distribution: float, low: 0.9, high: 0.995}
  gae_lambda: {distribution: float, low: 0.8, high: 0.99}
  clip_range: {distribution: float, low: 0.05, high: 0.3}
  policy_kwargs.log_std_init: {distribution: float, low: -2.5, high: 0.0}
  policy_kwargs.lstm_hidden_size: {distribution: categorical, choices: [32, 64, 128]}

# Search space of `ucpr tune --env UCPR-v0 --algo recurrent_ppo` (the shipped default; schema in
# ucpr_gym/training/tune/space.py). Each trial overrides the base agents.train config (RecurrentPPO,
# an LSTM policy) with the sampled values and trains it on the batched backend with -n steps,
# from training seeds 0…n_envs−1.
base: ../agents/recurrent_ppo_ucpr.yaml
# Minimise the RMS tracking error on the validation seeds 5000–5004 (an episode that ends early
# counts as the env's termination error, max_error_m). The held-out evaluation seeds of
# `ucpr evaluate` (10000+) are never seen while tuning.
objective: rms_error_m
validation: {seed: 5000, episodes: 5, evaluations: 4}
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

# Search space of `ucpr tune --env UCPR-Masts-v1 --algo recurrent_ppo` (the shipped default; schema
# in ucpr_gym/training/tune/space.py). Each trial overrides the base agents.train config
# (RecurrentPPO, an LSTM policy, 32 robots) with the sampled values and trains it on the batched
# backend with -n steps, from training seeds 0…n_envs−1.
base: ../agents/recurrent_ppo_masts_v1.yaml
# Maximise the success rate (the env's is_success at an episode's end) on the validation seeds
# 5000–5049, evaluated twice per trial; the held-out evaluation seeds of `ucpr evaluate`
# (10000+) are never seen while tuning.
objective: success
validation: {seed: 5000, episodes: 50, evaluations: 2}
params:
  learning_rate: {distribution: float, low: 1.0e-5, high: 1.0e-3, log: true}
  n_steps: {distribution: categorical, choices: [64, 128, 256]}
  batch_size: {distribution: categorical, choices: [256, 512, 1024]}
  n_epochs: {distribution: int, low: 3, high: 20}
  gamma: {distribution: float, low: 0.9, high: 0.995}
  gae_lambda: {distribution: float, low: 0.8, high: 0.99}
  clip_range: {distribution: float, low: 0.05, high: 0.3}
  policy_kwargs.log_std_init: {distribution: float, low: -4.0, high: -1.0}
  policy_kwargs.lstm_hidden_size: {distribution: categorical, choices: [32, 64, 128]}

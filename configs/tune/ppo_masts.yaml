# Search space of `ucpr tune --env UCPR-Masts-v0 --algo ppo` (the shipped default; schema in
# ucpr_gym/training/tune/space.py). Each trial overrides the base agents.train config with the
# sampled values and trains it on the batched backend with -n steps, from training seeds
# 0…n_envs−1.
base: ../agents/ppo_masts.yaml
# Maximise the return on the validation seeds 5000–5004 with the base config's reward weights
# (the validation env keeps them, so trials that sampled other weights stay comparable). The
# held-out evaluation seeds of `ucpr evaluate` (10000+) are never seen while tuning.
objective: episode_return
validation: {seed: 5000, episodes: 5, evaluations: 4}
params:
  learning_rate: {distribution: float, low: 3.0e-5, high: 3.0e-3, log: true}
  n_steps: {distribution: categorical, choices: [256, 512, 1024]}
  batch_size: {distribution: categorical, choices: [64, 128, 256]}
  n_epochs: {distribution: int, low: 3, high: 20}
  gamma: {distribution: float, low: 0.95, high: 0.999}
  gae_lambda: {distribution: float, low: 0.8, high: 0.99}
  clip_range: {distribution: float, low: 0.1, high: 0.4}
  policy_kwargs.log_std_init: {distribution: float, low: -3.0, high: 0.0}
  env_kwargs.reward_weights.clearance: {distribution: float, low: 0.2, high: 3.0}
  env_kwargs.reward_weights.collision: {distribution: float, low: 1.0, high: 30.0, log: true}
  env_kwargs.reward_weights.mast_effort: {distribution: float, low: 0.0, high: 0.5}

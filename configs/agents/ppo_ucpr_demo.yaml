# PPO for `make demo` on UCPR-v0's batched backend (rl-zoo3 schema; policy_kwargs as native YAML).
# Every robot of the batch starts its episode together, so a rollout of n_steps sees only that
# stretch of the loop: n_steps 512 covers a whole episode (500 steps) in every rollout. 64 robots
# x 64 steps ran faster per step but reached only 0.425 mm RMS at 1M steps (validation seeds
# 5000-5009, integral baseline 0.341 mm); this config 0.271 mm (seeds 5000-5019, integral 0.334
# mm). A small initial action std keeps the first rollouts near the feedforward (zero correction).
UCPR-v0:
  n_timesteps: 1000000
  policy: MlpPolicy
  n_envs: 16
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.98}
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [64, 64]
    activation_fn: tanh
    log_std_init: -2.0
    ortho_init: true

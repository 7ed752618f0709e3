# PPO for `make demo` on UCPR-v0's batched backend (rl-zoo3 schema; policy_kwargs as native YAML).
# Many robots per rollout are cheap on the batched backend; a small initial action std keeps the
# first rollouts near the feedforward (zero correction).
UCPR-v0:
  n_timesteps: 1000000
  policy: MlpPolicy
  n_envs: 64
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.98}
  n_steps: 64
  batch_size: 512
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

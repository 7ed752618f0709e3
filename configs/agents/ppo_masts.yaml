# PPO mast agent for UCPR-Masts-v0 (rl-zoo3 schema; policy_kwargs as native YAML, nothing eval'd).
# Episodes are 1000 steps (speed 4); the action is a mast target in the travel, so a
# moderate initial std explores configurations without jumping the targets end to end.
UCPR-Masts-v0:
  n_timesteps: 1000000
  policy: MlpPolicy
  n_envs: 4
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
  n_steps: 1024
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [128, 128]
    activation_fn: tanh
    log_std_init: -1.0
    ortho_init: true

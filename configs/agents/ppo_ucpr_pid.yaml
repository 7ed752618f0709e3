# PPO residual on top of the scripted integral controller (`integral`) for UCPR-v0: the learned
# action is added to the integral controller's, so training starts at its level.
UCPR-v0:
  n_timesteps: 300000
  residual_on: integral
  policy: MlpPolicy
  n_envs: 4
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
    log_std_init: -2.5
    ortho_init: true

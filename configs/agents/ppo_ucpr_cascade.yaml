# PPO residual on top of the scripted cascade controller (`cascade`: integrator + winch-encoder
# loop) for UCPR-v0: the learned action is added to the cascade's, so training starts at the
# strongest scripted baseline; the small initial std keeps the first rollouts there.
UCPR-v0:
  n_timesteps: 600000
  residual_on: cascade
  policy: MlpPolicy
  n_envs: 4
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.98}
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: lin_1e-4
  clip_range: 0.1
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [64, 64]
    activation_fn: tanh
    log_std_init: -3.0
    ortho_init: true

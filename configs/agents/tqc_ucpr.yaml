# TQC (sb3-contrib) residual agent for UCPR-v0 (rl-zoo3 schema).
UCPR-v0:
  n_timesteps: 100000
  policy: MlpPolicy
  n_envs: 1
  normalize: {norm_obs: true, norm_reward: false}
  learning_rate: 3.0e-4
  buffer_size: 200000
  learning_starts: 2000
  batch_size: 256
  tau: 0.01
  gamma: 0.98
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  target_entropy: -6.0
  policy_kwargs:
    net_arch: [128, 128]
    log_std_init: -3.0

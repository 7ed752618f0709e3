# TD3 residual agent for UCPR-v0 (rl-zoo3 schema).
UCPR-v0:
  n_timesteps: 100000
  policy: MlpPolicy
  n_envs: 1
  normalize: {norm_obs: true, norm_reward: false}
  learning_rate: 1.0e-3
  buffer_size: 200000
  learning_starts: 2000
  batch_size: 256
  gamma: 0.98
  train_freq: 1
  gradient_steps: 1
  noise_type: normal
  noise_std: 0.05
  policy_kwargs:
    net_arch: [128, 128]

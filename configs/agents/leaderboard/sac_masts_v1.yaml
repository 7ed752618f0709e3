# SAC (SBX) on UCPR-Masts-v1's batched backend: the base config of the leaderboard's SAC sweep
# (configs/tune/leaderboard/sac_masts_v1.yaml). One step is one decision (2 Hz, 40 per loop);
# 16 layouts step together and each vector step makes one gradient step.
UCPR-Masts-v1:
  framework: sbx
  n_timesteps: 200000
  policy: MlpPolicy
  n_envs: 16
  normalize: {norm_obs: true, norm_reward: false}
  learning_rate: 3.0e-4
  buffer_size: 1000000
  learning_starts: 5000
  batch_size: 256
  tau: 0.01
  gamma: 0.95
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs:
    net_arch: [256, 256]
    log_std_init: -3.0

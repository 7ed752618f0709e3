# SAC (SBX) on UCPR-v0's batched backend: the base config of the leaderboard's SAC sweep
# (configs/tune/leaderboard/sac_ucpr.yaml). 16 robots step together and each vector step makes one
# gradient step of a 256-sample batch (1 update per 16 env steps: 62,500 updates in the 1M-step
# budget). Replay ratio and robots are fixed by the protocol (compute: 1M steps in ~4 min on one core);
# the sweep samples the rest.
UCPR-v0:
  framework: sbx
  n_timesteps: 1000000
  policy: MlpPolicy
  n_envs: 16
  normalize: {norm_obs: true, norm_reward: false}
  learning_rate: 3.0e-4
  buffer_size: 1000000
  learning_starts: 10000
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

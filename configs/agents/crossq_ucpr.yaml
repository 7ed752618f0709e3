# CrossQ (SBX only: `framework: sbx`) for UCPR-v0 (rl-zoo3 schema), SAC's budget, batch and
# discount (sac_ucpr.yaml) with SBX's CrossQ defaults otherwise (batch-renormalised critics
# without target networks, lr 1e-3, policy_delay 3, critics 1024 x 1024). Not tuned.
UCPR-v0:
  framework: sbx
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
  policy_delay: 3
  ent_coef: auto
  target_entropy: -6.0

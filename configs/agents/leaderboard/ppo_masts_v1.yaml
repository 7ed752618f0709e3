# PPO from scratch on UCPR-Masts-v1's batched backend: the base config of the leaderboard's PPO
# sweep (configs/tune/leaderboard/ppo_masts_v1.yaml). One step is one decision (2 Hz, 40 per
# loop); 32 layouts x 128 decisions per rollout (about 3 loops each).
UCPR-Masts-v1:
  n_timesteps: 100000
  policy: MlpPolicy
  n_envs: 32
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.95}
  n_steps: 128
  batch_size: 256
  n_epochs: 10
  gamma: 0.95
  gae_lambda: 0.9
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [256, 256]
    activation_fn: tanh
    log_std_init: -1.0
    ortho_init: true

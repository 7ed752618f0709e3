# PPO residual on the scripted cascade (warm start) for UCPR-v0 on the batched backend
# (`--vec-env native`): 64 robots per rollout, 4096 steps per update, constant learning rate,
# small initial std (the residual starts at zero, i.e. at the cascade).
#   python -m agents.train --env UCPR-v0 --algo ppo \
#       --config configs/agents/ppo_ucpr_cascade_native.yaml --seed 0 --vec-env native
# Measured (docs/results/history.md): 5 training seeds (0, 2000, 4000, 6000, 8000), each the
# 399,872-step checkpoint of a run asked for 800k and stopped at the 30-min budget (27 min,
# five at once on 2 shared cores; constant learning rate, so n_timesteps 400000 gives the
# same run up to its last rollout). Held-out seeds 10000-10019: IQM 0.178 [0.178, 0.179] mm
# vs the cascade's 0.177 [0.161, 0.194], ripple 25.0 vs 24.6 N/s. The residual stays at the
# cascade: validation seeds 100-119, 0.192-0.194 mm vs the cascade's 0.192 at every checkpoint
# from 100k to 400k. Target (30 % below the best scripted) not reached.
UCPR-v0:
  n_timesteps: 400000
  residual_on: cascade
  policy: MlpPolicy
  n_envs: 64
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.98}
  n_steps: 64
  batch_size: 512
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [64, 64]
    activation_fn: tanh
    log_std_init: -3.0
    ortho_init: true

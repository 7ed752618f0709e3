# PPO residual on the calibrating cascade for UCPR-v0 on the batched backend: the control run of
# the asymmetric-critic pilot (ppo_ucpr_asymmetric.yaml is this config with
# `asymmetric_critic: true`, nothing else changed). The settings are those of
# ppo_ucpr_cascade_native.yaml (64 robots, 4096 steps per update, constant learning rate, a
# small initial std: the residual starts at zero, i.e. at its base) on the strongest base that
# runs batched.
#   ucpr train --env UCPR-v0 --algo ppo --config configs/agents/ppo_ucpr_calibrating_native.yaml
# Measured: docs/results/learners.md ("Pilots of a deployable UCPR-v0 learner").
UCPR-v0:
  n_timesteps: 2000000
  residual_on: calibrating_cascade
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

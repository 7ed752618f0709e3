# PPO residual on the calibrating cascade with a randomisation curriculum (UCPR-v0, batched
# backend): the training robots widen from the nominal one to the env's randomisation over the
# first half of the run. It is the control run ppo_ucpr_calibrating_native.yaml with
# `randomization_curriculum: 0.5`, nothing else changed.
#   ucpr train --env UCPR-v0 --algo ppo --config configs/agents/ppo_ucpr_curriculum.yaml
# Measured: docs/results/learners.md ("Pilots of a deployable UCPR-v0 learner").
UCPR-v0:
  n_timesteps: 2000000
  residual_on: calibrating_cascade
  randomization_curriculum: 0.5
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

# PPO fine-tuning of a policy cloned from the scripted integral controller (`integral`) on UCPR-v0:
#   python -m agents.imitate --env UCPR-v0 --expert integral --config configs/agents/ppo_ucpr_bc.yaml
#   python -m agents.train --env UCPR-v0 --algo ppo --config configs/agents/ppo_ucpr_bc.yaml \
#       --resume runs/bc/UCPR-v0_1
# The clone starts at the baseline's level, so the steps go to improving on it: a smaller
# learning rate, clip range and action std than from scratch keep the first updates from
# throwing the clone away. The tension-smoothness weight is 3x the default because the
# clone already has the baseline's ripple and the target is to not exceed it.
UCPR-v0:
  n_timesteps: 1000000
  env_kwargs:
    reward_weights: {tension_smoothness: 0.15}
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
    log_std_init: -2.5
    ortho_init: true

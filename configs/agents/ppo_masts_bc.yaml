# PPO fine-tuning of a mast policy cloned from the scripted mast planner on UCPR-Masts-v0:
#   python -m agents.imitate --env UCPR-Masts-v0 --config configs/agents/ppo_masts_bc.yaml
#   python -m agents.train --env UCPR-Masts-v0 --algo ppo --config configs/agents/ppo_masts_bc.yaml \
#       --resume runs/bc/UCPR-Masts-v0_1
# The clone avoids the obstacles but, off the planner's tension-checked configurations, lets a
# cable slacken; fine-tuning is for that. A small action std (0.08 of the half travel, ~2.5°
# and 16 mm) and learning rate keep the rollouts near the clone.
UCPR-Masts-v0:
  n_timesteps: 500000
  policy: MlpPolicy
  n_envs: 4
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
  n_steps: 1024
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_1e-4
  clip_range: 0.1
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [128, 128]
    activation_fn: tanh
    log_std_init: -2.5
    ortho_init: true

# PPO mast agent for UCPR-Masts-v1 (rl-zoo3 schema), also the network of its clone of the
# mast_route planner (docs/results/history.md, pretrained:UCPR-Masts-v1): 400 expert episodes on train
# layouts 200-1999 (layouts 0-199 kept for validation), then 4 DAgger rounds of 100 episodes
# the clone drives and the planner labels; the expert data are collected once and shared by
# the training seeds:
#   python -m agents.imitate --env UCPR-Masts-v1 --episodes 400 --dagger 4 --dagger-episodes 100 \
#       --epochs 100 --layouts 200-1999 --seed 0    # writes runs/bc/UCPR-Masts-v1_1/expert_rollouts.npz
#   python -m agents.imitate --env UCPR-Masts-v1 --episodes 400 --dagger 4 --dagger-episodes 100 \
#       --epochs 100 --layouts 200-1999 --seed 1 --expert-data runs/bc/UCPR-Masts-v1_1/expert_rollouts.npz
#   python -m agents.train --env UCPR-Masts-v1 --algo ppo --resume runs/bc/UCPR-Masts-v1_1
# One step is one decision (2 Hz, 40 per loop), so rollouts are short in steps but each costs
# 25 control steps; a small initial std and learning rate keep fine-tuning near the clone.
UCPR-Masts-v1:
  n_timesteps: 100000
  policy: MlpPolicy
  n_envs: 4
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.95}
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.95
  gae_lambda: 0.9
  learning_rate: lin_1e-4
  clip_range: 0.1
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [256, 256]
    activation_fn: tanh
    log_std_init: -2.5
    ortho_init: true

env: UCPR-Masts-v1
algo: ppo
method: bc+dagger
expert: mast_route
config: configs/agents/ppo_masts_v1.yaml
seed: 0
episodes: 400
dagger_rounds: 4
dagger_episodes: 100
epochs: 100
lr: 0.001
env_kwargs: {}
residual_on: null
seeds:
- 0
- 799
layouts:
- 200
- 1999
expert_data: runs/expert/bc/UCPR-Masts-v1_1/expert_rollouts.npz
obs_std_floor: 0.1
action_grid:
- 19
- 19
- 19
- 21
- 21
- 21
expert_seeds:
- 0
- 399
wall_s: 973
hyperparams:
  n_timesteps: 100000
  policy: MlpPolicy
  n_envs: 4
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.95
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
    net_arch:
    - 256
    - 256
    activation_fn: tanh
    log_std_init: -2.5
    ortho_init: true

env: UCPR-v0
algo: ppo
method: oracle-student dagger
expert: oracle
config: configs/agents/ppo_ucpr_student.yaml
seed: 0
episodes: 60
dagger_rounds: 4
dagger_episodes: 30
epochs: 30
lr: 0.001
ridge: 0.001
env_kwargs: {}
residual_on: cascade
frame_stack: 16
seeds:
- 0
- 179
wall_s: 497.3
hyperparams:
  n_timesteps: 400000
  residual_on: cascade
  frame_stack: 16
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.98
  policy_kwargs:
    net_arch: []
    log_std_init: -3.0

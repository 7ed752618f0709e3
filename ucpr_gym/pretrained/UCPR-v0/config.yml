env: UCPR-v0
algo: ppo
method: oracle-student dagger
expert: oracle
teacher_forget:
- vibration
config: configs/agents/ppo_ucpr_student_calibrating.yaml
seed: 4000
episodes: 60
dagger_rounds: 4
dagger_episodes: 30
epochs: 30
lr: 0.001
ridge: 0.001
env_kwargs: {}
residual_on: calibrating_cascade
frame_stack: 16
seeds:
- 4000
- 4179
wall_s: 140.9
hyperparams:
  n_timesteps: 400000
  residual_on: calibrating_cascade
  frame_stack: 16
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.98
  policy_kwargs:
    net_arch: []
    log_std_init: -3.0

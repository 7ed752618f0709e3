env: UCPR-v0
algo: ppo
config: configs/agents/ppo_ucpr_demo.yaml
seed: 0
n_timesteps: 1000000
n_envs: 16
vec_env: native
env_kwargs: {}
residual_on: null
eval_freq: 0
eval_episodes: 5
resumed_from: null
hyperparams:
  n_timesteps: 1000000
  policy: MlpPolicy
  n_envs: 16
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.98
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch:
    - 64
    - 64
    activation_fn: tanh
    log_std_init: -2.0
    ortho_init: true
n_timesteps_trained: 1007616

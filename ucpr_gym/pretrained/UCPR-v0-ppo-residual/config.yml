env: UCPR-v0
algo: ppo
config: configs/agents/ppo_ucpr_cascade_native.yaml
seed: 8000
n_timesteps: 800000
n_envs: 64
vec_env: native
env_kwargs: {}
residual_on: cascade
eval_freq: 100000
eval_episodes: 5
resumed_from: null
hyperparams:
  n_timesteps: 800000
  residual_on: cascade
  policy: MlpPolicy
  n_envs: 64
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.98
  n_steps: 64
  batch_size: 512
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch:
    - 64
    - 64
    activation_fn: tanh
    log_std_init: -3.0
    ortho_init: true
n_timesteps_trained: 399872
checkpoint: checkpoints/model_399872_steps.zip of UCPR-v0_5

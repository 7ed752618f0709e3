# The leaderboard's tuned config (docs/results/learners.md): the best trial of the sweep
# 'ppo-masts-v1-lb', written by `ucpr tune --report` and copied here unchanged below this line.
# Best trial 11 of study 'ppo-masts-v1-lb' (ucpr tune): validation episode_return = -119.223 after 50000 steps per trial.
# Base config: ppo_masts_v1.yaml; search space: ppo_masts_v1.yaml.
# Train it: ucpr train --env UCPR-Masts-v1 --algo ppo --config THIS_FILE
UCPR-Masts-v1:
  n_timesteps: 100000
  policy: MlpPolicy
  n_envs: 32
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.95
  n_steps: 64
  batch_size: 128
  n_epochs: 8
  gamma: 0.9853777272132835
  gae_lambda: 0.9484432101950621
  learning_rate: 0.002264249826350185
  clip_range: 0.24825973753518576
  ent_coef: 0.0029650528433790005
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch:
    - 256
    - 256
    activation_fn: tanh
    log_std_init: -2.319698075508091
    ortho_init: true

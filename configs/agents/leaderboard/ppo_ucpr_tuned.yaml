# The leaderboard's tuned config (docs/results/learners.md): the best trial of the sweep
# 'ppo-v0-200k', written by `ucpr tune --report` and copied here unchanged below this line.
# Best trial 21 of study 'ppo-v0-200k' (ucpr tune): validation rms_error_m = 0.00027387 after 200000 steps per trial.
# Base config: ppo_ucpr_demo.yaml; search space: ppo_ucpr.yaml.
# Train it: ucpr train --env UCPR-v0 --algo ppo --config THIS_FILE
UCPR-v0:
  n_timesteps: 1000000
  policy: MlpPolicy
  n_envs: 16
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.98
  n_steps: 512
  batch_size: 512
  n_epochs: 13
  gamma: 0.9260322400498747
  gae_lambda: 0.9181937126471896
  learning_rate: 0.00012133248605867413
  clip_range: 0.2895964115581052
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch:
    - 64
    - 64
    activation_fn: tanh
    log_std_init: -1.0836572839913465
    ortho_init: true
  env_kwargs:
    reward_weights:
      tension_margin: 1.1283392867135205
      tension_smoothness: 0.022963947640615524
      action_smoothness: 0.4540150431184141

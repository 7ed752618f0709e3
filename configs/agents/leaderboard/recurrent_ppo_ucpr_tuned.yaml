# The leaderboard's tuned config (docs/results/learners.md): the best trial of the sweep
# 'recurrent_ppo-v0-lb', written by `ucpr tune --report` and copied here unchanged below this line.
# Best trial 2 of study 'recurrent_ppo-v0-lb' (ucpr tune): validation rms_error_m = 0.000875837 after 150000 steps per trial.
# Base config: recurrent_ppo_ucpr.yaml; search space: recurrent_ppo_ucpr.yaml.
# Train it: ucpr train --env UCPR-v0 --algo recurrent_ppo --config THIS_FILE
UCPR-v0:
  n_timesteps: 1000000
  policy: MlpLstmPolicy
  n_envs: 16
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.98
  n_steps: 512
  batch_size: 2048
  n_epochs: 7
  gamma: 0.9408728621448508
  gae_lambda: 0.9797497483914313
  learning_rate: 0.00032664855438540165
  clip_range: 0.36033784056127105
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch:
    - 64
    - 64
    activation_fn: tanh
    log_std_init: -1.826407968669126
    ortho_init: true
    lstm_hidden_size: 32
    n_lstm_layers: 1
    shared_lstm: false
    enable_critic_lstm: false

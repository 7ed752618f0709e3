# RecurrentPPO (sb3-contrib) residual on the calibrating cascade for UCPR-v0 on the batched
# backend: the recurrent pilot. An LSTM actor (64 units) carries what it reads of the episode
# through it; the critic has no LSTM (the leaderboard's setting: 10x faster here). The rest
# as recurrent_ppo_ucpr.yaml, with the residual's small initial std (log_std_init -3, as the
# PPO residual pilots) and their 64 robots.
#   ucpr train --env UCPR-v0 --algo recurrent_ppo --config configs/agents/recurrent_ppo_ucpr_residual.yaml
# Measured: docs/results/learners.md ("Pilots of a deployable UCPR-v0 learner").
UCPR-v0:
  n_timesteps: 1000000
  residual_on: calibrating_cascade
  policy: MlpLstmPolicy
  n_envs: 64
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.98}
  n_steps: 128
  batch_size: 8192
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [64, 64]
    activation_fn: tanh
    log_std_init: -3.0
    ortho_init: true
    lstm_hidden_size: 64
    n_lstm_layers: 1
    shared_lstm: false
    enable_critic_lstm: false

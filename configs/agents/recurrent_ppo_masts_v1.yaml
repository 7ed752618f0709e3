# RecurrentPPO (sb3-contrib: PPO with an LSTM policy) mast agent for UCPR-Masts-v1 on its batched
# backend (rl-zoo3 schema): configs/agents/ppo_masts_v1.yaml's values on 32 robots, with a
# 64-unit LSTM (one layer, the critic with its own) in front of the 256 x 256 MLP heads. One
# step is one decision (2 Hz, 40 per loop), so n_steps 256 covers several episodes; minibatches
# of 1024 steps (8 per epoch).
UCPR-Masts-v1:
  n_timesteps: 100000
  policy: MlpLstmPolicy
  n_envs: 32
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.95}
  n_steps: 256
  batch_size: 1024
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
    lstm_hidden_size: 64
    n_lstm_layers: 1
    shared_lstm: false
    enable_critic_lstm: true

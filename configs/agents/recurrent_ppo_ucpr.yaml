# RecurrentPPO (sb3-contrib: PPO with an LSTM policy) on UCPR-v0's batched backend (rl-zoo3
# schema; policy_kwargs as native YAML). As configs/agents/ppo_ucpr_demo.yaml: every robot of
# the batch starts its episode together, so n_steps 512 covers a whole episode (500 steps) in
# every rollout, and a small initial action std keeps the first rollouts near the feedforward.
# The LSTM (64 units, one layer) sits between the observation and the actor's 64 x 64 MLP; the
# critic has no LSTM (a linear layer in its place: half the LSTM work per step).
# RecurrentPPO runs the LSTM step by step over each padded sequence of a minibatch, so a
# minibatch costs about as much as its longest sequence: one minibatch of the whole rollout
# (8192 steps) per epoch trains 2,960 env steps per CPU second against 300 with 4 minibatches
# and the critic's own LSTM (20k steps, torch at one thread; docs/training.md).
UCPR-v0:
  n_timesteps: 1000000
  policy: MlpLstmPolicy
  n_envs: 16
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.98}
  n_steps: 512
  batch_size: 8192
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [64, 64]
    activation_fn: tanh
    log_std_init: -2.0
    ortho_init: true
    lstm_hidden_size: 64
    n_lstm_layers: 1
    shared_lstm: false
    enable_critic_lstm: false

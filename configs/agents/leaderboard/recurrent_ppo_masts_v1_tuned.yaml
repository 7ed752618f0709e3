# The leaderboard's tuned config (docs/results/learners.md): the best trial of the sweep
# 'recurrent_ppo-masts-v1-lb', written by `ucpr tune --report` and copied here unchanged below this line.
# Best trial 0 of study 'recurrent_ppo-masts-v1-lb' (ucpr tune): validation episode_return = -157.693 after 30000 steps per trial.
# Base config: recurrent_ppo_masts_v1.yaml; search space: recurrent_ppo_masts_v1.yaml.
# Train it: ucpr train --env UCPR-Masts-v1 --algo recurrent_ppo --config THIS_FILE
UCPR-Masts-v1:
  n_timesteps: 100000
  policy: MlpLstmPolicy
  n_envs: 32
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.95
  n_steps: 64
  batch_size: 256
  n_epochs: 19
  gamma: 0.9598997820120807
  gae_lambda: 0.9835314818308161
  learning_rate: 0.0001417992799785408
  clip_range: 0.29264886339507346
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch:
    - 256
    - 256
    activation_fn: tanh
    log_std_init: -0.06904277517486834
    ortho_init: true
    lstm_hidden_size: 32
    n_lstm_layers: 1
    shared_lstm: false
    enable_critic_lstm: true

# Student of the privileged oracle for UCPR-v0: a linear residual on the cascade that sees the
# last 16 observations, fitted by DAgger to the oracle's action minus the cascade's (ridge
# regression in closed form; python -m agents.oracle_student). Only the network
# (net_arch: [] is a linear actor), the observation normalisation, frame_stack and residual_on
# matter for it: no reinforcement-learning steps are taken.
UCPR-v0:
  n_timesteps: 400000
  residual_on: cascade
  frame_stack: 16
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.98}
  policy_kwargs:
    net_arch: []
    log_std_init: -3.0

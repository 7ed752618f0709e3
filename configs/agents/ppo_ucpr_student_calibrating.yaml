# Student of the privileged oracle for UCPR-v0 on the calibrating cascade: the recipe of
# ppo_ucpr_student.yaml (a linear residual that sees the last 16 observations, fitted by
# DAgger to the oracle's action minus its base's; python -m agents.oracle_student), with the
# cascade that calibrates the masts online as the base (residual_on: calibrating_cascade).
UCPR-v0:
  n_timesteps: 400000
  residual_on: calibrating_cascade
  frame_stack: 16
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true, gamma: 0.98}
  policy_kwargs:
    net_arch: []
    log_std_init: -3.0

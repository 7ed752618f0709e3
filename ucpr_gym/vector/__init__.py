"""Batched backends: N robots stepped at once in numpy, as native Gymnasium vector envs.

- :mod:`~ucpr_gym.vector.physics`: the batched simulator (no pybullet), equal to
  :class:`ucpr_gym.sim.robot.UcprSim` substep for substep.
- :mod:`~ucpr_gym.vector.tracking`: ``UCPR-v0`` as a ``gymnasium.vector.VectorEnv``.
- :mod:`~ucpr_gym.vector.sb3_adapter` (needs stable-baselines3, so not imported here): an SB3
  ``VecEnv`` over any Gymnasium ``VectorEnv`` with same-step autoreset.
"""

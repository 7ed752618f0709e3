"""Vectorised UCPR environments: N robots stepped at once in numpy, and their adapters.

- :mod:`~ucpr_gym.vector.tracking`: ``UCPR-v0`` as a native ``gymnasium.vector.VectorEnv``
  (``gymnasium.make_vec("UCPR-v0", num_envs=N)``), equal to N PyBullet envs step for step;
  :mod:`~ucpr_gym.vector.masts` the same for ``UCPR-Masts-v0``.
- :mod:`~ucpr_gym.vector.physics`: the batched simulator (no pybullet), equal to
  :class:`ucpr_gym.sim.UcprSim` substep for substep; :mod:`~ucpr_gym.vector.kernel` its
  compiled loop (numba, optional) while the masts are held; :mod:`~ucpr_gym.vector.statics`
  the batched static equilibrium of the resets.
- :mod:`~ucpr_gym.vector.episodes` (per-sub-env episode data) and
  :mod:`~ucpr_gym.vector.infos` (Gymnasium's vector ``infos``, built batch-wise).

``ucpr_gym.vector.sb3_adapter`` (needs stable-baselines3) turns any Gymnasium ``VectorEnv``
with same-step autoreset into an SB3 ``VecEnv``; it is not imported here, so the core package
does not depend on SB3.
"""

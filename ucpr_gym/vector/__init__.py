"""Vectorised UCPR environments and their adapters.

``ucpr_gym.vector.sb3_adapter`` (needs stable-baselines3) turns any Gymnasium ``VectorEnv``
with same-step autoreset into an SB3 ``VecEnv``; it is not imported here, so the core package
does not depend on SB3.
"""

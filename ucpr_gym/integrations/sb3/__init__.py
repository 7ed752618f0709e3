"""Stable-Baselines3 ``VecEnv`` adapters over the native Gymnasium vector envs."""

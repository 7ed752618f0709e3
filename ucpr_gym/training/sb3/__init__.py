"""Stable-Baselines3 plumbing: algorithms, env construction, run folders, normalisation, saved
models."""

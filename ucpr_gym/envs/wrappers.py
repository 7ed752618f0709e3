"""Wrappers that change what a learned policy controls."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

__all__ = ["ResidualOnController", "residual_action"]


def residual_action(base: np.ndarray, residual: np.ndarray, scale: float) -> np.ndarray:
    """The env action of a residual policy: ``clip(base + scale · residual, ±1)`` (float32),
    ``base`` the scripted controller's action (any leading batch axes)."""
    return np.clip(base + scale * residual, -1.0, 1.0).astype(np.float32)


class ResidualOnController(gym.Wrapper):
    """The agent's action is added to a scripted controller's: ``a = clip(a_ctrl + k·a_agent)``.

    This turns a learned policy into a residual on top of a baseline (e.g. the ``pid`` of
    :mod:`ucpr_gym.baselines`), so learning starts at the baseline's performance. Spaces are
    unchanged; ``info["controller_action"]`` holds the controller's share.

    Args:
        env: a UCPR environment.
        make_controller: builds the controller from the env (``reset()``, ``act(obs, info)``).
        scale: weight k of the agent's action (> 0).
    """

    def __init__(self, env: gym.Env, make_controller: Callable[[gym.Env], Any], scale: float = 1.0):
        super().__init__(env)
        if not scale > 0:
            raise ValueError(f"scale must be > 0, got {scale!r}")
        self.controller = make_controller(env)
        self.scale = float(scale)
        self._obs: np.ndarray | None = None
        self._info: dict[str, Any] = {}

    def reset(self, **kwargs: Any):
        obs, info = self.env.reset(**kwargs)
        self.controller.reset()
        self._obs, self._info = obs, info
        return obs, info

    def step(self, action: np.ndarray):
        a = np.asarray(action, dtype=np.float32)
        if a.shape != self.action_space.shape or not np.all(np.isfinite(a)):
            raise ValueError(
                f"action must be finite with shape {self.action_space.shape}, got {a!r}"
            )
        base = np.asarray(self.controller.act(self._obs, self._info), dtype=np.float32)
        total = residual_action(base, a, self.scale)
        obs, reward, terminated, truncated, info = self.env.step(total)
        info["controller_action"] = base
        self._obs, self._info = obs, info
        return obs, reward, terminated, truncated, info

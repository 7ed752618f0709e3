"""Observation history for a policy (``frame_stack: N`` in an agent config): the last N
observations side by side, the same in training and in evaluation.

Training wraps the vector env in SB3's ``VecFrameStack`` (before ``VecNormalize``, so the
statistics are those of the stacked observation); :class:`ObservationHistory` replays the
same law for one env (``agents.evaluate`` on PyBullet, pretrained agents) with SB3's own
``StackedObservations``: at an episode's start the history is zeros with the first
observation in the last slot, then each step shifts it by one observation.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ucpr_gym.config_io import ConfigError

__all__ = [
    "MAX_FRAME_STACK",
    "ObservationHistory",
    "check_frame_stack",
    "frame_stack_of",
    "stack_vec_env",
]

#: Most frames a config may stack (50 = 1 s of UCPR-v0's control steps).
MAX_FRAME_STACK = 64


def check_frame_stack(value: Any, where: str) -> int:
    """``value`` as a frame count in 1…MAX_FRAME_STACK (``None``: 1), else ConfigError."""
    if value is None:
        return 1
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_FRAME_STACK:
        raise ConfigError(
            f"{where}: frame_stack must be an integer in 1…{MAX_FRAME_STACK}, got {value!r}"
        )
    return value


def frame_stack_of(cfg: dict[str, Any], where: str = "config.yml") -> int:
    """The frame count a run's ``config.yml`` records at its top level, where the trainer
    writes what it used (1 when it has none, as older runs and imitation runs; the config's
    ``hyperparams`` are what was asked, not what was used)."""
    return check_frame_stack(cfg.get("frame_stack"), where)


def stack_vec_env(venv: Any, n_stack: int) -> Any:
    """``VecFrameStack(venv, n_stack)``, or ``venv`` itself for one frame."""
    if n_stack == 1:
        return venv
    from stable_baselines3.common.vec_env import VecFrameStack  # optional: stable_baselines3

    return VecFrameStack(venv, n_stack)


class ObservationHistory:
    """The stacked observation of one env, as ``VecFrameStack`` builds it for a vector env.

    Args:
        observation_space: the env's (unstacked) ``Box`` observation space.
        n_stack: frames kept (1: observations pass through unchanged).
    """

    def __init__(self, observation_space: Any, n_stack: int):
        # optional: stable_baselines3
        from stable_baselines3.common.vec_env.stacked_observations import StackedObservations

        self.n_stack = int(n_stack)
        self._stack = StackedObservations(1, self.n_stack, observation_space)
        self.observation_space = self._stack.stacked_observation_space
        self._fresh = True

    def reset(self) -> None:
        """The next observation starts a new episode's history."""
        self._fresh = True

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Add ``obs`` (the env's observation, (obs,)) and return the stacked one."""
        batch = np.asarray(obs)[None]
        if self._fresh:
            self._fresh = False
            stacked = self._stack.reset(batch)
        else:
            stacked, _ = self._stack.update(batch, np.zeros(1, dtype=bool), [{}])
        return np.array(stacked[0])

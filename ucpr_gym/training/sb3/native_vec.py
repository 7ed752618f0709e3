"""``--vec-env native``: an env id's batched backend, the default vec env of training, and
one robot of it seen as a single env for evaluation (:class:`BatchedEnvView`).

An env id registered with a ``vector_entry_point`` has a native Gymnasium ``VectorEnv``
(``gymnasium.make_vec(id, num_envs=N)``) that steps all N robots at once. Training sees it
through SB3 (:func:`ucpr_gym.training.sb3.vec_envs.make_native_vec_env`); this module imports
no optional dependency (the command parsers read :data:`NATIVE`).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

from ucpr_gym.errors import CliError
from ucpr_gym.integrations.sb3.unbatch import unbatch_info

__all__ = [
    "NATIVE",
    "BatchedEnvView",
    "default_vec_env",
    "has_native_backend",
]

NATIVE = "native"


def has_native_backend(env_id: str) -> bool:
    """Whether ``env_id`` is registered with a ``vector_entry_point`` (a batched backend)."""
    try:
        spec = gym.spec(env_id)
    except gym.error.Error:
        return False
    return spec.vector_entry_point is not None


def default_vec_env(env_id: str, residual_on: str | None = None) -> str:
    """``native`` where ``env_id`` has a batched backend, else dummy (``residual_on`` is
    accepted for either: the batched controllers act on the batched backend)."""
    return NATIVE if has_native_backend(env_id) else "dummy"


class BatchedEnvView(gym.Env):
    """A one-robot batched env seen as a single ``gymnasium.Env`` (for evaluation).

    Wraps ``gymnasium.make_vec(env_id, num_envs=1, vectorization_mode="vector_entry_point",
    autoreset_mode=AutoresetMode.SAME_STEP)``: ``reset(seed, options)`` and ``step(action)``
    return sub-env 0's observation and info; the step that ends an episode returns its
    ``final_obs`` and ``final_info``, as the single env does. Call ``reset`` after an episode ends.
    """

    def __init__(self, env_id: str, env_kwargs: dict[str, Any] | None = None):
        if not has_native_backend(env_id):
            raise CliError(
                f"--backend batched: {env_id} has no batched backend (no vector_entry_point)"
            )
        self._unbatch = unbatch_info
        self.venv = gym.make_vec(
            env_id,
            num_envs=1,
            vectorization_mode="vector_entry_point",
            max_episode_steps=-1,
            autoreset_mode=AutoresetMode.SAME_STEP,  # the ended step's obs/info: final_*
            **(env_kwargs or {}),
        )
        self.observation_space = self.venv.single_observation_space
        self.action_space = self.venv.single_action_space
        self.render_mode = self.venv.render_mode
        self.metadata = dict(self.venv.metadata)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        obs, infos = self.venv.reset(seed=seed, options=options)
        return obs[0], self._unbatch(infos, 1)[0]

    def step(self, action: Any):
        obs, rewards, terminated, truncated, infos = self.venv.step(np.asarray(action)[None])
        if terminated[0] or truncated[0]:
            obs0, info = infos["final_obs"][0], self._unbatch(infos["final_info"], 1)[0]
        else:
            obs0, info = obs[0], self._unbatch(infos, 1)[0]
        return obs0, float(rewards[0]), bool(terminated[0]), bool(truncated[0]), info

    def render(self):
        frames = self.venv.render()
        if frames is None or (isinstance(frames, np.ndarray) and frames.ndim == 3):
            return frames
        return frames[0]

    def close(self) -> None:
        self.venv.close()
        super().close()

"""``--vec-env native``: train or evaluate on an env id's batched backend through SB3.

An env id registered with a ``vector_entry_point`` has a native Gymnasium ``VectorEnv``
(``gymnasium.make_vec(id, num_envs=N)``) that steps all N robots at once. SB3 sees it through
:class:`ucpr_gym.integrations.sb3.adapter.SB3VecEnvAdapter`, under ``VecMonitor`` (the per-env
``Monitor`` of the other vec envs cannot wrap a batched env).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from ucpr_gym.errors import CliError

__all__ = [
    "NATIVE",
    "BatchedEnvView",
    "default_vec_env",
    "has_native_backend",
    "make_native_vec_env",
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


def make_native_vec_env(
    env_id: str,
    n_envs: int,
    seed: int | None,
    env_kwargs: dict[str, Any] | None = None,
    monitor_dir: Path | None = None,
    residual_on: str | None = None,
) -> Any:
    """The batched env of ``env_id`` as an SB3 VecEnv, seeded ``seed … seed+n_envs−1``.

    ``gymnasium.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point",
    max_episode_steps=-1, **env_kwargs)`` (no extra time limit, as ``make_env_fn``) in
    :class:`~ucpr_gym.integrations.sb3.adapter.SB3VecEnvAdapter` under ``VecMonitor`` (writing
    ``monitor_dir/native.monitor.csv`` when given). ``residual_on`` (a name of
    :data:`~ucpr_gym.training.sb3.factory.RESIDUAL_BASES`) adds that scripted controller, batched
    over the N robots, to the agent's actions
    (:class:`~ucpr_gym.envs.vector_residual.ResidualOnBatchedController`), as
    :func:`~ucpr_gym.training.sb3.factory.make_env_fn` does for one env.

    Raises:
        CliError: ``env_id`` has no batched backend.
        ValueError: from the environment, for bad ``env_kwargs``.
    """
    if not has_native_backend(env_id):
        raise CliError(
            f"--vec-env native: {env_id} has no batched backend (no vector_entry_point); "
            "use --vec-env dummy or subproc"
        )
    from stable_baselines3.common.vec_env import VecMonitor

    from ucpr_gym.integrations.sb3.adapter import SB3VecEnvAdapter

    venv = gym.make_vec(
        env_id,
        num_envs=n_envs,
        vectorization_mode="vector_entry_point",
        max_episode_steps=-1,  # as make_env_fn: the env ends its own episodes
        **(env_kwargs or {}),
    )
    if residual_on is not None:
        from ucpr_gym.envs.vector_residual import ResidualOnBatchedController
        from ucpr_gym.training.sb3.factory import make_controller

        venv = ResidualOnBatchedController(venv, lambda v: make_controller(residual_on, v))
    adapter = SB3VecEnvAdapter(venv)
    if seed is not None:
        adapter.seed(seed)
    filename = None
    if monitor_dir is not None:
        Path(monitor_dir).mkdir(parents=True, exist_ok=True)
        filename = str(Path(monitor_dir) / NATIVE)
    return VecMonitor(adapter, filename=filename)


class BatchedEnvView(gym.Env):
    """A one-robot batched env seen as a single ``gymnasium.Env`` (for evaluation).

    Wraps ``gymnasium.make_vec(env_id, num_envs=1, vectorization_mode="vector_entry_point")``
    (same-step autoreset): ``reset(seed, options)`` and ``step(action)`` return sub-env 0's
    observation and info; the step that ends an episode returns its ``final_obs`` and
    ``final_info``, as the single env does. Call ``reset`` after an episode ends.
    """

    def __init__(self, env_id: str, env_kwargs: dict[str, Any] | None = None):
        from ucpr_gym.integrations.sb3.adapter import unbatch_info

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

"""The vector envs SB3 trains on: ``native`` (an env id's batched backend through
:class:`~ucpr_gym.integrations.sb3.adapter.SB3VecEnvAdapter`, under ``VecMonitor``: the per-env
``Monitor`` of the other vec envs cannot wrap a batched env), ``dummy`` or ``subproc``.

Part of the ``train`` extra: imports stable-baselines3.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecMonitor

from ucpr_gym.checks import check_memory_count
from ucpr_gym.envs.masts.vector_v0 import SUB_ENV_BYTES as MASTS_ENV_BYTES
from ucpr_gym.envs.tracking.vector import SUB_ENV_BYTES as TRACKING_ENV_BYTES
from ucpr_gym.envs.vector_residual import ResidualOnBatchedController
from ucpr_gym.errors import CliError
from ucpr_gym.integrations.sb3.adapter import SB3VecEnvAdapter, make_batched
from ucpr_gym.training.sb3.environments import make_controller, make_env_fn
from ucpr_gym.training.sb3.factory import vec_env_class
from ucpr_gym.training.sb3.native_vec import NATIVE, has_native_backend

__all__ = [
    "PYBULLET_ENV_BYTES",
    "SUBPROC_WORKER_BYTES",
    "check_n_envs",
    "make_native_vec_env",
    "make_vec",
    "native_base",
]

#: Memory per PyBullet env of a dummy or subproc VecEnv (measured: 28 MB for UCPR-v0).
PYBULLET_ENV_BYTES = 32_000_000
#: Memory per SubprocVecEnv worker process (a Python process with the package and SB3 imported:
#: 240 MB max RSS measured; a worker itself was not measured).
SUBPROC_WORKER_BYTES = 256_000_000
_NATIVE_ENV_BYTES = {
    "UCPR-v0": TRACKING_ENV_BYTES,
    "UCPR-Masts-v0": MASTS_ENV_BYTES,
    "UCPR-Masts-v1": MASTS_ENV_BYTES,
}


def native_base(venv: Any) -> Any:
    """The batched env (the Gymnasium ``VectorEnv``, unwrapped) under the SB3 wrappers of a
    ``--vec-env native`` VecEnv (:func:`make_native_vec_env`, then any VecFrameStack or
    VecNormalize); ``None`` for a dummy or subproc VecEnv."""
    inner = venv
    while not isinstance(inner, SB3VecEnvAdapter) and hasattr(inner, "venv"):
        inner = inner.venv
    return inner.venv.unwrapped if isinstance(inner, SB3VecEnvAdapter) else None


def check_n_envs(env_id: str, n_envs: int, vec_env: str) -> None:
    """Refuse ``--n-envs`` above what the available memory holds at the measured memory per
    env of ``vec_env`` (:func:`ucpr_gym.checks.check_memory_count`): CliError naming the bound."""
    per_env = (
        _NATIVE_ENV_BYTES.get(env_id, PYBULLET_ENV_BYTES)
        if vec_env == NATIVE
        else PYBULLET_ENV_BYTES + (SUBPROC_WORKER_BYTES if vec_env == "subproc" else 0)
    )
    try:
        check_memory_count("--n-envs", n_envs, per_env)
    except ValueError as err:
        raise CliError(f"{err} (--vec-env {vec_env})") from None


def make_native_vec_env(
    env_id: str,
    n_envs: int,
    seed: int | None,
    env_kwargs: dict[str, Any] | None = None,
    monitor_dir: Path | None = None,
    residual_on: str | None = None,
) -> Any:
    """The batched env of ``env_id`` as an SB3 VecEnv, seeded ``seed … seed+n_envs−1``.

    ``make_batched(env_id, n_envs, max_episode_steps=-1, **env_kwargs)`` (no extra time limit, as
    ``make_env_fn``; same-step autoreset, as the adapter and the residual wrapper need) in
    :class:`~ucpr_gym.integrations.sb3.adapter.SB3VecEnvAdapter` under ``VecMonitor`` (writing
    ``monitor_dir/native.monitor.csv`` when given). ``residual_on`` (a name of
    :data:`~ucpr_gym.training.sb3.factory.RESIDUAL_BASES`) adds that scripted controller, batched
    over the N robots, to the agent's actions
    (:class:`~ucpr_gym.envs.vector_residual.ResidualOnBatchedController`), as
    :func:`~ucpr_gym.training.sb3.environments.make_env_fn` does for one env.

    Raises:
        CliError: ``env_id`` has no batched backend.
        ValueError: from the environment, for bad ``env_kwargs``.
    """
    if not has_native_backend(env_id):
        raise CliError(
            f"--vec-env native: {env_id} has no batched backend (no vector_entry_point); "
            "use --vec-env dummy or subproc"
        )
    venv = make_batched(
        env_id,
        n_envs,
        max_episode_steps=-1,  # as make_env_fn: the env ends its own episodes
        **(env_kwargs or {}),
    )
    if residual_on is not None:
        venv = ResidualOnBatchedController(venv, lambda v: make_controller(residual_on, v))
    adapter = SB3VecEnvAdapter(venv)
    if seed is not None:
        adapter.seed(seed)
    filename = None
    if monitor_dir is not None:
        Path(monitor_dir).mkdir(parents=True, exist_ok=True)
        filename = str(Path(monitor_dir) / NATIVE)
    return VecMonitor(adapter, filename=filename)


def make_vec(
    env_id: str,
    env_kwargs: dict[str, Any],
    n_envs: int,
    seed: int,
    vec_env: str,
    monitor_dir: Path | None,
    residual_on: str | None = None,
):
    """The training (or evaluation) vec env of ``vec_env``: ``native`` (:func:`make_native_vec_env`)
    or SB3's ``make_vec_env`` of :func:`~ucpr_gym.training.sb3.environments.make_env_fn` in a
    ``dummy`` or ``subproc`` VecEnv (with a Monitor per env writing to ``monitor_dir``)."""
    if vec_env == NATIVE:
        return make_native_vec_env(env_id, n_envs, seed, env_kwargs, monitor_dir, residual_on)
    return make_vec_env(
        lambda: make_env_fn(env_id, env_kwargs, residual_on),
        n_envs=n_envs,
        seed=seed,
        vec_env_cls=vec_env_class(vec_env, n_envs),
        monitor_dir=None if monitor_dir is None else str(monitor_dir),
    )

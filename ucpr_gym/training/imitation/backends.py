"""Where ``ucpr imitate`` runs its episodes: the PyBullet env one episode at a time, or the env
id's batched backend (its native vector env, ``gymnasium.make_vec(id, num_envs=N)``) N at a
time, with the expert built on it (one row per sub-env).

The scripted experts of ``UCPR-Masts-v0``/``-v1`` and the ``UCPR-v0`` controllers but the
oracle act on a batch (:mod:`ucpr_gym.baselines`); built on the vector env they give every row
the action the same expert gives on ``gymnasium.make`` of the id with that row's seed, so the
batched backend collects the same episodes (``tests/training/test_imitate_batched.py``).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from ucpr_gym.baselines.registry import SINGLE_ENV_ONLY
from ucpr_gym.errors import CliError
from ucpr_gym.training.sb3.native_vec import has_native_backend

__all__ = [
    "BACKENDS",
    "BATCHED",
    "BATCHED_ENVS",
    "PYBULLET",
    "batchable",
    "check_backend",
    "default_backend",
    "make_batched",
]

PYBULLET, BATCHED = "pybullet", "batched"
#: ``--backend`` choices.
BACKENDS = (PYBULLET, BATCHED)
#: Sub-envs of the batched backend (fewer when a collection has fewer episodes). Expert
#: collection of 40 ``mast_route`` episodes on ``UCPR-Masts-v1`` took 17.8 s on the PyBullet
#: env, 2.05 s with 16 sub-envs, 1.37 s with 40 (``benchmarks/bench_imitate_collect.py``); the
#: default DAgger round has 30 episodes.
BATCHED_ENVS = 32


def default_backend(env_id: str) -> str:
    """``batched`` where ``env_id`` has a batched backend, else ``pybullet``."""
    return BATCHED if has_native_backend(env_id) else PYBULLET


def batchable(env_id: str, expert: str) -> bool:
    """Whether the expert ``expert`` of ``env_id`` runs on the batched backend (every
    scripted baseline but those of :data:`~ucpr_gym.baselines.registry.SINGLE_ENV_ONLY`)."""
    return has_native_backend(env_id) and expert not in SINGLE_ENV_ONLY


def check_backend(env_id: str, backend: str) -> str:
    """``backend`` checked for ``env_id`` (CliError naming a bad one)."""
    if backend not in BACKENDS:
        raise CliError(f"--backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    if backend == BATCHED and not has_native_backend(env_id):
        raise CliError(
            f"--backend batched: {env_id} has no batched backend (no vector_entry_point); "
            "use --backend pybullet"
        )
    return backend


def make_batched(env_id: str, env_kwargs: dict[str, Any], num_envs: int) -> Any:
    """The native vector env of ``env_id`` with ``num_envs`` sub-envs, Gymnasium's default
    autoreset (``NEXT_STEP``) and no step limit of its own (the env ends its episodes, as
    :func:`~ucpr_gym.training.sb3.environments.make_env_fn`'s); a keyword the env does not
    take raises CliError naming it."""
    try:
        return gym.make_vec(
            env_id,
            num_envs=num_envs,
            vectorization_mode="vector_entry_point",
            max_episode_steps=-1,
            **env_kwargs,
        )
    except TypeError as err:
        raise CliError(f"--env-kwargs / env_kwargs for {env_id}: {err}") from None

"""The envs the training commands build: ``gymnasium.make`` of a UCPR id, optionally a residual
on a scripted controller (:func:`make_controller`), and the check that an env starts.

Kept apart from :mod:`ucpr_gym.training.sb3.factory` because it imports the scripted
baselines, which the command parsers do not need.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from ucpr_gym.baselines import (
    CalibratingCascade,
    CascadeController,
    FeedbackController,
    canonical_baseline_name,
)
from ucpr_gym.config_io import ConfigError
from ucpr_gym.envs.wrappers import ResidualOnController
from ucpr_gym.errors import CliError
from ucpr_gym.training.sb3.factory import RESIDUAL_BASES

__all__ = ["check_env_starts", "make_controller", "make_env_fn"]


def check_env_starts(
    env_id: str, env_kwargs: dict[str, Any], residual_on: str | None, seed: int
) -> None:
    """Make and reset one env as training will (so that kwargs failing at ``make`` or at
    ``reset`` fail before any run folder exists); unknown kwargs raise CliError."""
    env = make_env_fn(env_id, env_kwargs, residual_on)
    try:
        env.reset(seed=seed)
    finally:
        env.close()


def make_controller(name: str, env: gym.Env) -> Any:
    """The scripted controller ``name`` of ``RESIDUAL_BASES`` for ``env``."""
    if canonical_baseline_name(name) == "integral":
        return FeedbackController.for_env(env)
    if name == "cascade":
        return CascadeController.for_env(env)
    if name == "calibrating_cascade":
        return CalibratingCascade.for_env(env)
    raise ConfigError(f"residual_on must be one of {RESIDUAL_BASES}, got {name!r}")


def make_env_fn(
    env_id: str,
    env_kwargs: dict[str, Any],
    residual_on: str | None = None,
) -> gym.Env:
    """``gymnasium.make`` for a UCPR env; the env ends its own episodes, so no extra TimeLimit.

    ``residual_on`` wraps it so that actions are residuals on a scripted controller.
    Invalid kwargs raise ValueError from the environment's constructor; a keyword the env does
    not take (from ``--env-kwargs`` or a run folder's ``config.yml``) raises CliError naming it.
    """
    try:
        env = gym.make(f"ucpr_gym:{env_id}", max_episode_steps=-1, **env_kwargs)
    except TypeError as err:  # an argument the env does not take
        reason = str(err).split(" was raised from")[0]  # gymnasium appends the kwargs
        raise CliError(f"--env-kwargs / env_kwargs for {env_id}: {reason}") from None
    if residual_on is not None:
        env = ResidualOnController(env, lambda e: make_controller(residual_on, e))
    return env

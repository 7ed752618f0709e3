"""The registry of scripted baselines: which ones fit an env, in which order, and their names.

Every baseline has one interface (``name``, ``reset()``, ``act(obs, info) -> action``);
:func:`scripted_baselines` builds all that fit an env, :func:`tracking_baselines` and
:func:`mast_baselines` those of one task. A baseline is chosen elsewhere by its ``name``;
:func:`canonical_baseline_name` maps a deprecated alias to it.
"""

from __future__ import annotations

import warnings
from typing import Any

import gymnasium as gym

from ucpr_gym.baselines.calibration import CalibratingCascade
from ucpr_gym.baselines.identification import IdentifiedFeedforward
from ucpr_gym.baselines.masts import FixedMasts, MastPlannerPolicy, mast_scenes
from ucpr_gym.baselines.oracle import OracleFeedforward
from ucpr_gym.baselines.tracking import (
    CascadeController,
    FeedbackController,
    ZeroCorrection,
    single_env_of,
)
from ucpr_gym.envs.masts.v0 import UcprMastsEnv
from ucpr_gym.envs.masts.v1 import UcprMastsV1Env
from ucpr_gym.envs.tracking.env import UcprTrackingEnv
from ucpr_gym.errors import UcprDeprecationWarning
from ucpr_gym.masts.route import MastRoutePlanner

__all__ = [
    "BASELINE_ALIASES",
    "SINGLE_ENV_ONLY",
    "canonical_baseline_name",
    "default_expert",
    "mast_baselines",
    "scripted_baselines",
    "tracking_baselines",
]

#: Deprecated names of scripted baselines, still accepted wherever a baseline is named (with a
#: ``DeprecationWarning``). The tuned feedback controller has k_p = k_d = 0: a pure integrator,
#: so it is called ``integral``.
BASELINE_ALIASES = {"pid": "integral"}

#: Baselines that read one env's episode (the oracle plans it; ``identified_feedforward``
#: plans it from its estimates): built on a single env only, not on a native vector env.
SINGLE_ENV_ONLY = ("oracle", "identified_feedforward")


def canonical_baseline_name(name: str) -> str:
    """``name`` with a deprecated alias (``pid``) replaced by the baseline's name (``integral``),
    warning (``DeprecationWarning``) when it was an alias."""
    if name in BASELINE_ALIASES:
        warnings.warn(
            f"the baseline name {name!r} is deprecated; use {BASELINE_ALIASES[name]!r}",
            UcprDeprecationWarning,
            stacklevel=2,
        )
    return BASELINE_ALIASES.get(name, name)


def tracking_baselines(env: gym.Env) -> list[Any]:
    """Every scripted baseline for a ``UCPR-v0`` instance (same interface): the privileged
    ``oracle`` (bound to ``env``: evaluate it on the env it was built for; a single env only),
    ``zero``, for ``action_mode="cartesian"`` ``integral``, ``cascade`` and
    ``calibrating_cascade`` (the cascade with the online mast calibration,
    :mod:`ucpr_gym.baselines.calibration`), and last ``identified_feedforward`` (the
    oracle's feedforward planned on the draw identified online,
    :mod:`ucpr_gym.baselines.identification`: the strongest deployable one; bound to ``env``
    and a single env only, like the oracle). On the batched vector env each of the others
    has one row per sub-env."""
    n = int(getattr(env.unwrapped, "num_envs", 1))
    single = single_env_of(env) is env.unwrapped
    out: list[Any] = [OracleFeedforward.for_env(env)] if single else []
    out.append(ZeroCorrection(num_envs=n))
    if getattr(single_env_of(env), "action_mode", "cartesian") == "cartesian":
        out.append(FeedbackController.for_env(env))
        out.append(CascadeController.for_env(env))
        out.append(CalibratingCascade.for_env(env))
    if single:
        out.append(IdentifiedFeedforward.for_env(env))
    return out


def mast_baselines(env: gym.Env) -> list[Any]:
    """Every scripted baseline for a ``UCPR-Masts-v0``/``-v1`` instance or its native vector env
    (same interface; on a vector env one row per sub-env, :mod:`ucpr_gym.baselines.masts`).

    On v1 the last (the default expert of ``ucpr imitate``) is ``mast_route``, the whole-loop
    planner the scenario bank verifies every layout with.
    """
    single, n, _ = mast_scenes(env)
    baselines = [FixedMasts(num_envs=n), MastPlannerPolicy(env)]
    if isinstance(single, UcprMastsV1Env):
        baselines.append(MastPlannerPolicy(env, name="mast_route", planner_cls=MastRoutePlanner))
    return baselines


def default_expert(env: Any) -> str:
    """The name of the strongest scripted baseline of ``env`` that also runs on its batched
    backend (the last of :func:`scripted_baselines` not in :data:`SINGLE_ENV_ONLY`):
    ``calibrating_cascade``, ``mast_planner`` or ``mast_route``, what ``ucpr imitate`` clones
    unless told otherwise."""
    return [b.name for b in scripted_baselines(env) if b.name not in SINGLE_ENV_ONLY][-1]


def scripted_baselines(env: Any) -> list[Any]:
    """Every scripted baseline that fits ``env`` (a UCPR environment, wrapped or not, or its
    native vector env: the batch controllers, one row per sub-env); some (``oracle``,
    ``mast_planner``) read the episode from ``env``, so run each on the env it was built for."""
    base = env.unwrapped
    if isinstance(single_env_of(env), UcprTrackingEnv):
        return tracking_baselines(env)
    if isinstance(mast_scenes(env)[0], UcprMastsEnv):
        return mast_baselines(env)
    raise ValueError(f"no scripted baselines for {type(base).__name__}")

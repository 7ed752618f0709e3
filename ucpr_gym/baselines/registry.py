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
from ucpr_gym.baselines.masts import FixedMasts, MastPlannerPolicy
from ucpr_gym.baselines.oracle import OracleFeedforward
from ucpr_gym.baselines.tracking import CascadeController, FeedbackController, ZeroCorrection
from ucpr_gym.envs.masts.v0 import UcprMastsEnv
from ucpr_gym.envs.masts.v1 import UcprMastsV1Env
from ucpr_gym.envs.tracking.env import UcprTrackingEnv
from ucpr_gym.errors import UcprDeprecationWarning
from ucpr_gym.masts.route import MastRoutePlanner

__all__ = [
    "BASELINE_ALIASES",
    "canonical_baseline_name",
    "mast_baselines",
    "scripted_baselines",
    "tracking_baselines",
]

#: Deprecated names of scripted baselines, still accepted wherever a baseline is named (with a
#: ``DeprecationWarning``). The tuned feedback controller has k_p = k_d = 0: a pure integrator,
#: so it is called ``integral``.
BASELINE_ALIASES = {"pid": "integral"}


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
    ``oracle`` (bound to ``env``: evaluate it on the env it was built for), ``zero`` and, for
    ``action_mode="cartesian"``, ``integral``, ``cascade`` and ``calibrating_cascade`` (the
    cascade with the online mast calibration, :mod:`ucpr_gym.baselines.calibration`: the
    strongest, last)."""
    out: list[Any] = [OracleFeedforward.for_env(env), ZeroCorrection()]
    if getattr(env.unwrapped, "action_mode", "cartesian") == "cartesian":
        out.append(FeedbackController.for_env(env))
        out.append(CascadeController.for_env(env))
        out.append(CalibratingCascade.for_env(env))
    return out


def mast_baselines(env: gym.Env) -> list[Any]:
    """Every scripted baseline for a ``UCPR-Masts-v0``/``-v1`` instance (same interface).

    On v1 the last (the default expert of ``ucpr imitate``) is ``mast_route``, the whole-loop
    planner the scenario bank verifies every layout with.
    """
    baselines = [FixedMasts(), MastPlannerPolicy(env)]
    if isinstance(env.unwrapped, UcprMastsV1Env):
        baselines.append(MastPlannerPolicy(env, name="mast_route", planner_cls=MastRoutePlanner))
    return baselines


def scripted_baselines(env: Any) -> list[Any]:
    """Every scripted baseline that fits ``env`` (a UCPR environment, wrapped or not); some
    (``oracle``, ``mast_planner``) read the episode from ``env``, so run each on the env it
    was built for."""
    base = env.unwrapped
    if isinstance(base, UcprTrackingEnv):
        return tracking_baselines(env)
    if isinstance(base, UcprMastsEnv):
        return mast_baselines(env)
    raise ValueError(f"no scripted baselines for {type(base).__name__}")

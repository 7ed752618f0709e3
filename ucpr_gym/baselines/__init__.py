"""Scripted policies with one interface: ``name``, ``reset()``, ``act(obs, info) -> action``."""

from __future__ import annotations

from typing import Any

from ucpr_gym.baselines.calibration import CalibratingCascade, MastOffsetEstimator
from ucpr_gym.baselines.masts import FixedMasts, MastPlannerPolicy, mast_baselines
from ucpr_gym.baselines.oracle import OracleFeedforward
from ucpr_gym.baselines.tracking import (
    CascadeController,
    FeedbackController,
    ZeroCorrection,
    tracking_baselines,
)

__all__ = [
    "BASELINE_ALIASES",
    "CalibratingCascade",
    "CascadeController",
    "FeedbackController",
    "FixedMasts",
    "MastOffsetEstimator",
    "MastPlannerPolicy",
    "OracleFeedforward",
    "ZeroCorrection",
    "canonical_baseline_name",
    "mast_baselines",
    "scripted_baselines",
    "tracking_baselines",
]


#: Older names of scripted baselines, still accepted wherever a baseline is named. The tuned
#: feedback controller has k_p = k_d = 0: a pure integrator, so it is called ``integral``.
BASELINE_ALIASES = {"pid": "integral"}


def canonical_baseline_name(name: str) -> str:
    """``name`` with an alias (``pid``) replaced by the baseline's name (``integral``)."""
    return BASELINE_ALIASES.get(name, name)


def scripted_baselines(env: Any) -> list[Any]:
    """Every scripted baseline that fits ``env`` (a UCPR environment, wrapped or not); some
    (``oracle``, ``mast_planner``) read the episode from ``env``, so run each on the env it
    was built for."""
    from ucpr_gym.envs.masts.v0 import UcprMastsEnv
    from ucpr_gym.envs.tracking.env import UcprTrackingEnv

    base = env.unwrapped
    if isinstance(base, UcprTrackingEnv):
        return tracking_baselines(env)
    if isinstance(base, UcprMastsEnv):
        return mast_baselines(env)
    raise ValueError(f"no scripted baselines for {type(base).__name__}")

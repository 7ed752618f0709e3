"""Scripted policies with one interface: ``name``, ``reset()``, ``act(obs, info) -> action``.

The controllers live by task (:mod:`.tracking`, :mod:`.calibration`, :mod:`.identification`,
:mod:`.oracle`, :mod:`.masts`); :mod:`.registry` says which fit an env and holds their names.
"""

from __future__ import annotations

from ucpr_gym.baselines.calibration import CalibratingCascade, MastOffsetEstimator
from ucpr_gym.baselines.identification import IdentifiedFeedforward
from ucpr_gym.baselines.masts import FixedMasts, MastPlannerPolicy
from ucpr_gym.baselines.oracle import OracleFeedforward
from ucpr_gym.baselines.registry import (
    BASELINE_ALIASES,
    canonical_baseline_name,
    default_expert,
    mast_baselines,
    scripted_baselines,
    tracking_baselines,
)
from ucpr_gym.baselines.tracking import CascadeController, FeedbackController, ZeroCorrection

__all__ = [
    "BASELINE_ALIASES",
    "CalibratingCascade",
    "CascadeController",
    "FeedbackController",
    "FixedMasts",
    "IdentifiedFeedforward",
    "MastOffsetEstimator",
    "MastPlannerPolicy",
    "OracleFeedforward",
    "ZeroCorrection",
    "canonical_baseline_name",
    "default_expert",
    "mast_baselines",
    "scripted_baselines",
    "tracking_baselines",
]

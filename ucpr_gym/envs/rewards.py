"""Named, pure reward terms over a leading batch axis (larger is better, most are ≤ 0).

Every term takes arrays whose leading axes are a batch (``(...)`` below: any shape, ``()``
for one env) and returns an array of that batch shape; the last axis of a per-cable or
per-joint input is the cable or joint. An environment's reward is
:func:`weighted_sum` of the terms; every term goes into ``info`` under ``reward_terms`` so
that a run can be read term by term.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

__all__ = [
    "action_smoothness",
    "clearance",
    "collision",
    "failure",
    "mast_effort",
    "slack",
    "tension_margin",
    "tension_smoothness",
    "tracking",
    "weighted_sum",
]


def tracking(error_m: np.ndarray, scale_m: float) -> np.ndarray:
    """−|e| / scale (...): a 1-scale error costs 1 per step (linear, so small errors count)."""
    return -np.asarray(error_m, dtype=float) / scale_m


def tension_margin(tensions_n: np.ndarray, safe_n: float) -> np.ndarray:
    """−Σ_i max(0, (T_safe − T_i) / T_safe)² of (..., cable): zero while every T_i ≥ T_safe."""
    deficit = np.maximum(safe_n - np.asarray(tensions_n, dtype=float), 0.0) / safe_n
    return -np.vecdot(deficit, deficit)


def slack(n_slack_cables: np.ndarray) -> np.ndarray:
    """−(number of cables that went slack during the step) (...)."""
    return -np.asarray(n_slack_cables, dtype=float)


def tension_smoothness(tension_rate_n_s: np.ndarray, scale_n_s: float) -> np.ndarray:
    """−mean_i (dT_i/dt / scale)² of (..., cable): penalises ripple and jerky loading."""
    r = np.asarray(tension_rate_n_s, dtype=float) / scale_n_s
    return -np.vecdot(r, r) / r.shape[-1]


def action_smoothness(action: np.ndarray, previous_action: np.ndarray) -> np.ndarray:
    """−mean (a − a_prev)² over the last (action) axis (actions in [−1, 1])."""
    d = np.asarray(action, dtype=float) - np.asarray(previous_action, dtype=float)
    return -np.vecdot(d, d) / d.shape[-1]


def clearance(min_clearance_m: np.ndarray, safe_m: float) -> np.ndarray:
    """Hinge −max(0, (d_safe − d) / d_safe) (...): zero while every cable keeps d_safe from
    the obstacles, and for an infinite distance (no obstacle)."""
    return -np.maximum(0.0, (safe_m - np.asarray(min_clearance_m, dtype=float)) / safe_m)


def collision(n_colliding_cables: np.ndarray) -> np.ndarray:
    """−(number of cables touching an obstacle) (...)."""
    return -np.asarray(n_colliding_cables, dtype=float)


def mast_effort(mast_delta: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """−mean (Δmast / scale)² over the last (joint) axis: the mast motion of one step."""
    d = np.asarray(mast_delta, dtype=float) / np.asarray(scale, dtype=float)
    return -np.mean(d**2, axis=-1)


def failure(terminated: np.ndarray) -> np.ndarray:
    """−1 where the step ends the episode by a failure (``terminated``), else 0 (...).

    Every other term is ≤ 0, so without this one ending an episode early (a slack cable, an
    overload) is the cheapest way out of paying them: agents learn to fail on purpose.
    """
    return 0.0 - np.asarray(terminated, dtype=float)


def weighted_sum(terms: Mapping[str, np.ndarray], weights: Mapping[str, float]) -> np.ndarray:
    """``Σ_k weights[k] · terms[k]`` (...), summed in the order of ``terms``."""
    return sum(weights[name] * value for name, value in terms.items())

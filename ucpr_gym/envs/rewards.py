"""Named, pure reward terms. Each returns a float (larger is better, most are ≤ 0).

An environment's reward is ``Σ weight_k · term_k``; every term goes into ``info`` under
``reward_terms`` so that a run can be read term by term.
"""

from __future__ import annotations

import math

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
]


def tracking(error_m: float, scale_m: float) -> float:
    """−|e| / scale: a 1-scale error costs 1 per step (linear, so small errors still count)."""
    return -float(error_m) / scale_m


def tension_margin(tensions_n: np.ndarray, safe_n: float) -> float:
    """−Σ_i max(0, (T_safe − T_i) / T_safe)²: zero while every cable keeps ≥ T_safe."""
    deficit = np.maximum(safe_n - np.asarray(tensions_n, dtype=float), 0.0) / safe_n
    return -float(deficit @ deficit)


def slack(n_slack_cables: int) -> float:
    """−(number of cables that went slack during the step)."""
    return -float(n_slack_cables)


def tension_smoothness(tension_rate_n_s: np.ndarray, scale_n_s: float) -> float:
    """−mean_i (dT_i/dt / scale)²: penalises tension ripple and jerky loading."""
    r = np.asarray(tension_rate_n_s, dtype=float) / scale_n_s
    return -float(r @ r) / r.size


def action_smoothness(action: np.ndarray, previous_action: np.ndarray) -> float:
    """−mean (a − a_prev)² over the action components (actions in [−1, 1])."""
    d = np.asarray(action, dtype=float) - np.asarray(previous_action, dtype=float)
    return -float(d @ d) / d.size


def clearance(min_clearance_m: float, safe_m: float) -> float:
    """Hinge −max(0, (d_safe − d) / d_safe): zero while every cable keeps d_safe from obstacles."""
    if not math.isfinite(min_clearance_m):
        return 0.0
    return -max(0.0, (safe_m - float(min_clearance_m)) / safe_m)


def collision(n_colliding_cables: int) -> float:
    """−(number of cables touching an obstacle)."""
    return -float(n_colliding_cables)


def mast_effort(mast_delta: np.ndarray, scale: np.ndarray) -> float:
    """−mean (Δmast / scale)²: the mast motion commanded in one step, per joint scale."""
    d = np.asarray(mast_delta, dtype=float) / np.asarray(scale, dtype=float)
    return -float(np.mean(d**2))


def failure(terminated: bool) -> float:
    """−1 on the step that ends the episode by a failure (``terminated``), else 0.

    Every other term is ≤ 0, so without this one ending an episode early (a slack cable, an
    overload) is the cheapest way out of paying them: agents learn to fail on purpose.
    """
    return -1.0 if terminated else 0.0

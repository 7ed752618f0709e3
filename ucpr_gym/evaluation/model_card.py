"""The metrics section of a pretrained agent's ``MODEL_CARD.md``, from an evaluation's
``episodes.csv``: per metric the mean over the evaluation episodes and its 95 % percentile
bootstrap confidence interval (resampling episodes), in the format
:func:`ucpr_gym.evaluation.pretrained.card_metrics` reads back.

    python -m ucpr_gym.cli.model_card runs/eval/episodes.csv pretrained:UCPR-v0

The metrics are those of the env the episodes come from: :data:`MASTS_CARD_METRICS` for the
mast envs (every episode has an obstacle, so a finite ``min_clearance_m``), else
:data:`CARD_METRICS` (the tracking env's clearance is ``inf``).
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ucpr_gym.evaluation.intervals import mean_ci

__all__ = [
    "CARD_METRICS",
    "MASTS_CARD_METRICS",
    "bootstrap_ci",
    "episode_values",
    "metrics_table",
]

#: (episodes.csv column, card label, scale) of the metrics a UCPR-v0 card reports.
CARD_METRICS = (
    ("rms_error_m", "RMS err [mm]", 1e3),
    ("max_error_m", "max err [mm]", 1e3),
    ("tension_ripple_n_s", "ripple RMS dT/dt [N/s]", 1.0),
    ("min_tension_n", "min T [N]", 1.0),
    ("slack_events", "slack steps", 1.0),
    ("episode_return", "return", 1.0),
    ("success", "success rate", 1.0),
)
#: The same for a ``UCPR-Masts-v0``/``-v1`` card (the columns of the masts table of
#: docs/results/history.md).
MASTS_CARD_METRICS = (
    ("collision_free", "collision-free", 1.0),
    ("whole_loop", "whole loops", 1.0),
    ("success", "success rate", 1.0),
    ("min_clearance_m", "min clearance [mm]", 1e3),
    ("slack_steps", "slack steps", 1.0),
    ("tension_ripple_n_s", "ripple RMS dT/dt [N/s]", 1.0),
    ("mast_travel", "mast travel", 1.0),
    ("episode_return", "return", 1.0),
)


def episode_values(episodes_csv: Path, policy: str, column: str) -> np.ndarray:
    """The ``column`` of every episode of ``policy`` in an ``episodes.csv``.

    Raises:
        ValueError: the policy has no episode in the file.
    """
    with open(episodes_csv, newline="") as fh:
        rows = [r for r in csv.DictReader(fh) if r["policy"] == policy]
    if not rows:
        raise ValueError(f"{episodes_csv}: no episodes of policy {policy!r}")
    return np.array(
        [float(r[column] == "True" if r[column] in ("True", "False") else r[column]) for r in rows]
    )


def bootstrap_ci(values: np.ndarray) -> tuple[float, float]:
    """95 % percentile-bootstrap interval of the mean of ``values`` (episodes resampled), as
    :func:`ucpr_gym.evaluation.intervals.mean_ci` computes it for ``agents.evaluate``."""
    _, low, high = mean_ci(np.asarray(values, dtype=float))
    return low, high


def metrics_table(episodes_csv: Path, policy: str, metrics: Sequence | None = None) -> str:
    """The ``## Metrics`` table of ``policy``'s episodes: | metric | value | 95 % CI |
    (``metrics`` default: those of the episodes' env, see the module docstring)."""
    if metrics is None:
        clearance = episode_values(episodes_csv, policy, "min_clearance_m")
        metrics = MASTS_CARD_METRICS if np.isfinite(clearance).all() else CARD_METRICS
    lines = ["| metric | value | 95 % CI |", "|---|---|---|"]
    for column, label, scale in metrics:
        x = scale * episode_values(episodes_csv, policy, column)
        low, high = bootstrap_ci(x)
        lines.append(f"| {label} | {x.mean():.4g} | [{low:.4g}, {high:.4g}] |")
    return "\n".join(lines) + "\n"

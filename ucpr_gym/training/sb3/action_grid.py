"""A policy's action grid (``action_grid`` in a run's ``config.yml``): the policy's action
snapped to the nearest point of an even grid over [−1, 1] per action dimension.

Why: the whole-loop mast planner ``mast_route`` (:mod:`ucpr_gym.masts.route`) sets
its targets on a grid over each mast's travel (19 angles × 21 heights) and holds one until
its programme moves to another, so its actions are piecewise constant. A regression clone
of it is a continuous function of the observation: its small errors (0.02 of the half
travel, RMS) change the targets a little at every decision, the mast drives keep starting
and stopping, and the cable tensions ripple 2.3× as much as under the planner — the slack
steps that failed the clone's episodes (docs/results/history.md). Snapping the clone's action to
the planner's grid restores piecewise-constant targets: the network still decides where
the masts go, the grid only says which targets exist.

:class:`ActionGrid` holds the number of points per dimension (point ``j`` of ``n`` is
``−1 + 2 j/(n − 1)``); ``ucpr imitate --action-grid expert`` records the expert's grid, the
DAgger rounds drive with the snapped action, and
:class:`~ucpr_gym.training.sb3.model_policy.SB3Policy` snaps at evaluation, so the run folder
and ``pretrained:`` agents replay the same policy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ucpr_gym.config_io import ConfigError

__all__ = ["ActionGrid", "action_grid_of", "expert_action_grid"]

#: Most points per dimension a config may ask for.
MAX_GRID_POINTS = 10_001


@dataclass(frozen=True)
class ActionGrid:
    """Even grids over [−1, 1]: ``points[i]`` (≥ 2) points for action dimension ``i``."""

    points: tuple[int, ...]

    def __post_init__(self) -> None:
        if not self.points or any(
            isinstance(n, bool) or not isinstance(n, int) or not 2 <= n <= MAX_GRID_POINTS
            for n in self.points
        ):
            raise ValueError(
                f"action_grid: a list of integers in 2…{MAX_GRID_POINTS}, one per action "
                f"dimension, got {list(self.points)!r}"
            )
        # Kept as Python floats: snap runs once per decision inside the timed policy call,
        # where a loop over a few floats costs less than numpy's clip alone.
        object.__setattr__(self, "_per_unit", tuple((n - 1) / 2.0 for n in self.points))
        object.__setattr__(self, "_step", tuple(2.0 / (n - 1) for n in self.points))

    def snap(self, action: np.ndarray) -> np.ndarray:
        """The nearest grid point of ``action`` (n,) per dimension, clipped to [−1, 1]
        (float32; a point is computed in float64 first, as the env's own
        ``action_for_targets`` computes the expert's). A NaN or infinite entry is passed
        through unchanged, so that the env refuses it by name as it would unsnapped."""
        a = np.asarray(action)
        if a.shape != (len(self.points),):
            raise ValueError(
                f"action_grid: an action of {len(self.points)} numbers, got shape {a.shape}"
            )
        values = a.tolist()
        return np.array(
            [
                round((min(max(v, -1.0), 1.0) + 1.0) * k) * h - 1.0 if math.isfinite(v) else v
                for v, k, h in zip(values, self._per_unit, self._step, strict=True)
            ],
            dtype=np.float32,
        )

    def to_config(self) -> list[int]:
        """The value ``config.yml`` records."""
        return list(self.points)


def action_grid_of(cfg: dict[str, Any], n_actions: int, where: str) -> ActionGrid | None:
    """The grid a run's ``config.yml`` records (``None`` when it has none, as every run
    trained without one); ``ConfigError`` naming ``where`` for a bad value."""
    value = cfg.get("action_grid")
    if value is None:
        return None
    if not isinstance(value, list):
        raise ConfigError(f"{where}: action_grid must be a list, got {value!r}")
    try:
        grid = ActionGrid(tuple(value))
    except ValueError as err:
        raise ConfigError(f"{where}: {err}") from None
    if len(grid.points) != n_actions:
        raise ConfigError(
            f"{where}: action_grid has {len(grid.points)} entries, the env's action has "
            f"{n_actions} dimensions"
        )
    return grid


def expert_action_grid(expert: Any) -> ActionGrid | None:
    """The grid an expert's actions lie on (``expert.action_grid_points()``), or ``None``
    when its actions are not on a fixed grid (every expert but ``mast_route``)."""
    points = getattr(expert, "action_grid_points", lambda: None)()
    return None if points is None else ActionGrid(tuple(int(n) for n in points))

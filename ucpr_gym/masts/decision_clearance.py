"""Cable-obstacle clearance inside a decision: computed when it is read, batched otherwise.

Within a ``UCPR-Masts-v1`` decision, a control step before the last needs its clearance at
once only to know whether a cable touches an obstacle (that ends the episode); the reward
(read at the end of the decision) needs it only where it is below the safe distance, and
``info`` only the decision's minimum. The distance from a segment to a convex obstacle is
1-Lipschitz in the segment's end points: if no end point of cable i moved by more than δ_i
since a step whose clearance d_i was computed, its clearance now is at least ``d_i − δ_i``,
less the grid refinement's error of :func:`~ucpr_gym.geometry.segment_distances` (below
1e-7 m for metre-long cables; :data:`ALLOWANCE_M` leaves ten times that).

:class:`DecisionClearance` keeps the last computed clearance and gives that bound. A step
whose bound is > 0 cannot collide: its clearance is *deferred*. At the end of the decision
:meth:`DecisionClearance.resolve` computes, in one batched call, the deferred steps whose
bound is below the safe distance (their reward term needs the value), then those whose bound
is below the decision's minimum so far (``info``). The others keep their bound, which is
≥ the safe distance, where the clearance reward term is 0 whatever the distance. The results
are those of computing every step (the batched distances equal the per-step ones bit for bit).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ucpr_gym.geometry import Obstacle, segment_distances

__all__ = ["ALLOWANCE_M", "DecisionClearance"]

#: What the bound subtracts beyond the end points' motion (the grid refinement's error).
ALLOWANCE_M = 1e-6


class DecisionClearance:
    """The last computed clearance of an episode and the deferred steps of a decision.

    Args:
        safe_m: the distance from which the clearance reward term is 0 (> 0).
    """

    def __init__(self, safe_m: float):
        self.safe_m = float(safe_m)
        self._ref: tuple[list, list, list] | None = None

    def reset(self) -> None:
        """Forget the reference (a new episode)."""
        self._ref = None

    def computed(self, p_m: np.ndarray, pulley_m: np.ndarray, min_distance_m: np.ndarray) -> None:
        """Record the computed per-cable clearance (3,) at end-effector ``p_m``, pulleys
        (3, 3): the reference of the next bounds."""
        self._ref = (p_m.tolist(), pulley_m.tolist(), min_distance_m.tolist())

    def bound(self, p_m: np.ndarray, pulley_m: np.ndarray) -> np.ndarray:
        """Per cable (3,), a lower bound of its clearance at end-effector ``p_m``, pulleys
        (3, 3) (−inf before any computed clearance)."""
        return np.array(self.bound_floats(p_m, pulley_m))

    def bound_floats(self, p_m: np.ndarray, pulley_m: np.ndarray) -> list[float]:
        """:meth:`bound` as a list of 3 floats (what the env's hot loop reads)."""
        if self._ref is None:
            return [-math.inf] * 3
        p0, a0, d0 = self._ref
        (x, y, z), (x0, y0, z0) = p_m.tolist(), p0
        dp = math.sqrt((x - x0) ** 2 + (y - y0) ** 2 + (z - z0) ** 2)
        return [
            d - max(dp, math.sqrt((a - u) ** 2 + (b - v) ** 2 + (c - w) ** 2)) - ALLOWANCE_M
            for d, (a, b, c), (u, v, w) in zip(d0, pulley_m.tolist(), a0, strict=True)
        ]

    def resolve(
        self,
        known_m: list[np.ndarray | None],
        bounds_m: list[Sequence[float]],
        segments: list[tuple[np.ndarray, np.ndarray]],
        obstacles: Sequence[Obstacle],
    ) -> tuple[list[float], float]:
        """The clearances the decision's reward reads and its minimum.

        Args:
            known_m: per control step, its computed per-cable clearance (3,) or None
                (deferred).
            bounds_m: per step, the per-cable bounds (3,) (read where deferred).
            segments: per step, the cable end points (B (3, 3), A (3, 3)).
            obstacles: the scene.

        Returns:
            Per step the clearance to score it with (its smallest, computed where it is
            below the safe distance, else a value ≥ the safe distance), and the decision's
            smallest clearance (that of every step computed).
        """
        n = len(known_m)
        value = np.array([b if d is None else d for d, b in zip(known_m, bounds_m, strict=True)])
        exact = np.array([[d is not None] * 3 for d in known_m]).reshape(n, 3)
        # the cables whose clearance the reward may read, then those below the minimum
        self._compute(value, exact, ~exact & (value < self.safe_m), segments, obstacles)
        low = value[exact].min(initial=np.inf)
        self._compute(value, exact, ~exact & (value < low), segments, obstacles)
        low = value[exact].min(initial=np.inf)
        return value.min(axis=1).tolist(), float(low)

    @staticmethod
    def _compute(
        value: np.ndarray,
        exact: np.ndarray,
        todo: np.ndarray,
        segments: list[tuple[np.ndarray, np.ndarray]],
        obstacles: Sequence[Obstacle],
    ) -> None:
        """Compute the (step, cable) clearances where ``todo`` (n, 3), in one call."""
        steps, cables = np.nonzero(todo)
        if len(steps) == 0:
            return
        b = np.array([segments[i][0][c] for i, c in zip(steps, cables, strict=True)])
        a = np.array([segments[i][1][c] for i, c in zip(steps, cables, strict=True)])
        value[steps, cables] = segment_distances(b, a, obstacles).min(axis=1)
        exact[steps, cables] = True

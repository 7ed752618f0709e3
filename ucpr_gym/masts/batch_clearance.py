"""Cable-obstacle clearance of N robots at once, each in its own scene, and its deferral.

:class:`ObstacleRows` holds the obstacles of N scenes (up to a few per scene) as arrays and
measures segments of any of them in one call
(:func:`ucpr_gym.geometry.paired_segment_distances`, compiled for boxes and cylinders where
numba is installed: :func:`~ucpr_gym.masts.clearance_kernel.paired_grid_distances`); each
result is that of :func:`~ucpr_gym.geometry.segment_distances` for the segment and its
scene, bit for bit. :class:`BatchedDecisionClearance` is
:class:`~ucpr_gym.masts.decision_clearance.DecisionClearance` for N robots: the same bound
(the distance is 1-Lipschitz in the segment's end points) and the same resolution at the end
of a decision, so that a batched ``UCPR-Masts-v1`` computes the clearances a decision reads
and defers the others, with the results of computing every control step.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ucpr_gym.geometry import (
    SEGMENT_GRIDS,
    Box,
    Cylinder,
    Obstacle,
    Sphere,
    paired_segment_distances,
)
from ucpr_gym.masts import clearance_kernel
from ucpr_gym.masts.decision_clearance import ALLOWANCE_M

__all__ = ["BatchedDecisionClearance", "ObstacleRows"]

_KINDS = (Sphere, Box, Cylinder)
_EXTRA = {Sphere: 1, Box: 5, Cylinder: 2}
_COMPILED = {Box: clearance_kernel.BOX, Cylinder: clearance_kernel.CYLINDER}


def _extra(o: Obstacle) -> list[float]:
    """The shape parameters of ``o`` as :func:`~ucpr_gym.geometry.obstacle_arrays` gives them."""
    if isinstance(o, Sphere):
        return [o.radius_m]
    if isinstance(o, Box):
        return [*o.half_extents_m, math.cos(o.yaw_rad), math.sin(o.yaw_rad)]
    return [o.radius_m, o.height_m / 2]


class ObstacleRows:
    """The obstacles of ``num_rows`` scenes, at most ``slots`` each.

    Args:
        num_rows: N scenes (every one empty at first).
        slots: the most obstacles a scene holds.
    """

    def __init__(self, num_rows: int, slots: int):
        self.slots = int(slots)
        self._has = {k: np.zeros((num_rows, slots), dtype=bool) for k in _KINDS}
        self._centers = {k: np.zeros((num_rows, slots, 3)) for k in _KINDS}
        self._extras = {k: np.ones((num_rows, slots, _EXTRA[k])) for k in _KINDS}

    def set_row(self, i: int, obstacles: Sequence[Obstacle]) -> None:
        """Scene ``i`` is now ``obstacles`` (ValueError: more than ``slots``)."""
        if len(obstacles) > self.slots:
            raise ValueError(f"a scene holds at most {self.slots} obstacles, got {len(obstacles)}")
        for k in _KINDS:
            self._has[k][i] = False
        for j, o in enumerate(obstacles):
            kind = type(o)
            if kind not in _KINDS:
                raise TypeError(f"not an obstacle: {o!r}")
            self._has[kind][i, j] = True
            self._centers[kind][i, j] = o.center_m
            self._extras[kind][i, j] = _extra(o)

    def distances(self, rows: np.ndarray, start_m: np.ndarray, end_m: np.ndarray) -> np.ndarray:
        """Clearance (Q,) of segments start→end (Q, 3), segment q in scene ``rows[q]``: the
        smallest distance to its scene's obstacles (inf for an empty scene)."""
        out = np.full(len(rows), np.inf)
        d = end_m - start_m
        for kind in _KINDS:
            q, s = np.nonzero(self._has[kind][rows])
            if len(q) == 0:
                continue
            r = rows[q]
            args = (self._centers[kind][r, s], self._extras[kind][r, s], start_m[q], d[q])
            if clearance_kernel.AVAILABLE and kind in _COMPILED:  # the same operations
                dist = clearance_kernel.paired_grid_distances(_COMPILED[kind], *args, SEGMENT_GRIDS)
            else:
                dist = paired_segment_distances(kind, *args)
            np.minimum.at(out, q, dist)
        return out


class BatchedDecisionClearance:
    """The last computed per-cable clearance of N robots and the deferred steps of a decision.

    Args:
        num_rows: N.
        safe_m: the distance from which the clearance reward term is 0 (> 0).
    """

    def __init__(self, num_rows: int, safe_m: float):
        self.safe_m = float(safe_m)
        self._valid = np.zeros(num_rows, dtype=bool)
        self._p = np.zeros((num_rows, 3))
        self._pulley = np.zeros((num_rows, 3, 3))
        self._d = np.zeros((num_rows, 3))

    def reset(self, mask: np.ndarray) -> None:
        """Forget the reference of the rows of ``mask`` (new episodes)."""
        self._valid[mask] = False

    def computed(
        self, mask: np.ndarray, p_m: np.ndarray, pulley_m: np.ndarray, min_distance_m: np.ndarray
    ) -> None:
        """Record the computed per-cable clearance (N, 3) of the rows of ``mask`` at
        end-effector ``p_m`` (N, 3), pulleys (N, 3, 3): the reference of their next bounds."""
        self._valid[mask] = True
        self._p[mask], self._pulley[mask] = p_m[mask], pulley_m[mask]
        self._d[mask] = min_distance_m[mask]

    def bound(self, p_m: np.ndarray, pulley_m: np.ndarray) -> np.ndarray:
        """Per robot and cable (N, 3), a lower bound of the clearance at end-effector
        ``p_m`` (N, 3), pulleys (N, 3, 3): :meth:`DecisionClearance.bound
        <ucpr_gym.masts.decision_clearance.DecisionClearance.bound>` of each row (−inf
        before any computed clearance)."""
        dp = p_m - self._p
        moved = np.sqrt(np.sum(dp * dp, axis=-1))
        da = pulley_m - self._pulley
        pulley_moved = np.sqrt(np.sum(da * da, axis=-1))
        out = self._d - np.maximum(moved[:, None], pulley_moved) - ALLOWANCE_M
        out[~self._valid] = -np.inf
        return out

    def resolve(
        self,
        value_m: np.ndarray,
        exact: np.ndarray,
        ran: np.ndarray,
        segments: tuple[np.ndarray, np.ndarray],
        rows: ObstacleRows,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The clearances a decision's reward reads and each robot's minimum.

        Args:
            value_m: per control step, robot and cable (T, N, 3): the computed clearance
                where ``exact``, else the bound; changed in place.
            exact: (T, N, 3) bool, changed in place.
            ran: (T, N) bool, the steps each robot ran (its episode had not ended).
            segments: the cable end points (B, A), each (T, N, 3, 3).
            rows: the robots' scenes.

        Returns:
            Per step and robot (T, N) the clearance to score it with (its smallest, computed
            where it is below the safe distance, else a value ≥ the safe distance), and per
            robot (N,) the decision's smallest clearance (that of every step it ran).
        """
        live = ran[..., None]
        self._compute(value_m, exact, live & ~exact & (value_m < self.safe_m), segments, rows)
        low = np.where(exact & live, value_m, np.inf).min(axis=(0, 2))
        self._compute(value_m, exact, live & ~exact & (value_m < low[:, None]), segments, rows)
        low = np.where(exact & live, value_m, np.inf).min(axis=(0, 2))
        return value_m.min(axis=2), low

    @staticmethod
    def _compute(
        value_m: np.ndarray,
        exact: np.ndarray,
        todo: np.ndarray,
        segments: tuple[np.ndarray, np.ndarray],
        rows: ObstacleRows,
    ) -> None:
        """Compute the (step, robot, cable) clearances where ``todo``, in one call."""
        t, n, c = np.nonzero(todo)
        if len(t) == 0:
            return
        value_m[t, n, c] = rows.distances(n, segments[0][t, n, c], segments[1][t, n, c])
        exact[t, n, c] = True

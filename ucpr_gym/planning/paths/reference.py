"""A reference trajectory: a path + a planner, sampled at any time (vectorised).

``method`` is ``"unplanned"`` (the given path itself, velocity jumps at the vertices) or one of
the rest-to-rest profiles of :mod:`ucpr_gym.planning.profiles` (``"quintic"``, ``"cycloid"``,
``"double_s"``), applied per axis between that axis's knots (:meth:`PiecewisePath.knot_times_s`).
``speed`` time-scales the loop: speed 2 runs it in half the time.

``method="topp"`` is the time-optimal timing of the path itself
(:func:`ucpr_gym.planning.timing.topp.time_optimal`, needs ``toppra``) for ``robot`` (default: the
paper's robot); ``speed`` is then the fraction of the time-optimal speed (1: at the limits) and
``topp_smooth_s`` optionally smooths it (:func:`ucpr_gym.planning.timing.topp_smooth.smooth`). The
optimal timing is computed once per (path, robot, smoothing) and cached.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from ucpr_gym.checks import check_positive, check_sample_count, check_times
from ucpr_gym.params import RobotParams, default_robot
from ucpr_gym.planning.paths.segments import PiecewisePath
from ucpr_gym.planning.profiles import PROFILES, make_profile

__all__ = ["ALL_METHODS", "METHODS", "TOPP", "AxisSegment", "Reference"]

METHODS = ("unplanned", *PROFILES)
TOPP = "topp"
ALL_METHODS = (*METHODS, TOPP)


@functools.lru_cache(maxsize=32)
def _optimal(path: PiecewisePath, robot: RobotParams, smooth_s: float | None):
    from ucpr_gym.planning.timing.topp import time_optimal  # optional: toppra

    plan = time_optimal(path, robot)
    if smooth_s is not None:
        from ucpr_gym.planning.timing.topp_smooth import smooth  # optional: toppra

        plan = smooth(plan, smooth_s)
    return plan


@dataclass(frozen=True)
class AxisSegment:
    """One planned piece of one axis: a profile between two knots (times on the scaled clock)."""

    axis: int
    t0_s: float
    t1_s: float
    profile: object


@dataclass(frozen=True)
class Reference:
    """Planned (or unplanned) reference of the end-effector position.

    Attributes:
        path: the given path (at its own timing; ``speed`` is applied on top).
        method: "unplanned", "quintic", "cycloid", "double_s" or "topp".
        speed: time-scale factor > 0 (with "topp": fraction of the time-optimal speed).
        robot: the robot whose limits "topp" meets (None: the paper's robot).
        topp_smooth_s: optional smoothing window of the "topp" timing, s.
    """

    path: PiecewisePath
    method: str = "quintic"
    speed: float = 1.0
    robot: RobotParams | None = None
    topp_smooth_s: float | None = None
    _scaled: PiecewisePath = field(init=False, repr=False, compare=False)
    _segments: tuple[tuple[AxisSegment, ...], ...] = field(init=False, repr=False, compare=False)
    _topp: object = field(init=False, repr=False, compare=False, default=None)

    def __post_init__(self) -> None:
        if self.method not in ALL_METHODS:
            raise ValueError(f"unknown method {self.method!r}; valid: {', '.join(ALL_METHODS)}")
        object.__setattr__(self, "speed", check_positive("speed", self.speed))
        if self.method == TOPP:
            if self.topp_smooth_s is not None:
                check_positive("topp_smooth_s", self.topp_smooth_s)
            robot = default_robot() if self.robot is None else self.robot
            plan = _optimal(self.path, robot, self.topp_smooth_s).at_speed(self.speed)
            object.__setattr__(self, "_topp", plan)
            object.__setattr__(self, "_scaled", plan.scaled_path)
            object.__setattr__(self, "_segments", ())
            return
        scaled = self.path.scaled(self.speed)
        object.__setattr__(self, "_scaled", scaled)
        segs: list[tuple[AxisSegment, ...]] = []
        if self.method != "unplanned":
            for axis in range(3):
                knots = scaled.knot_times_s(axis)
                pos = scaled.sample(knots)[0][:, axis]
                segs.append(
                    tuple(
                        AxisSegment(
                            axis,
                            float(t0),
                            float(t1),
                            make_profile(self.method, float(p0), float(p1), float(t1 - t0)),
                        )
                        for t0, t1, p0, p1 in zip(
                            knots[:-1], knots[1:], pos[:-1], pos[1:], strict=True
                        )
                    )
                )
        object.__setattr__(self, "_segments", tuple(segs))

    @property
    def duration_s(self) -> float:
        return self._topp.duration_s if self._topp is not None else self._scaled.duration_s

    @property
    def scaled_path(self) -> PiecewisePath:
        """The given path at this reference's speed."""
        return self._scaled

    def axis_segments(self, axis: int) -> tuple[AxisSegment, ...]:
        """The planned pieces of one axis (empty for "unplanned" and "topp")."""
        if self.method in ("unplanned", TOPP):
            return ()
        return self._segments[axis]

    def sample(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity, acceleration and jerk at times ``t_s`` (N,), each (N, 3)."""
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        if self.method == "unplanned":
            return self._scaled.sample(t)
        if self._topp is not None:
            return self._topp.sample(t)
        check_times(t, self.duration_s)
        out = [np.empty((t.size, 3)) for _ in range(4)]
        for axis, pieces in enumerate(self._segments):
            bounds = np.array([pieces[0].t0_s] + [s.t1_s for s in pieces])
            idx = np.clip(np.searchsorted(bounds, t, side="right") - 1, 0, len(pieces) - 1)
            for k, piece in enumerate(pieces):
                m = idx == k
                if np.any(m):
                    tau = np.clip(t[m] - piece.t0_s, 0.0, piece.t1_s - piece.t0_s)
                    for o, val in zip(out, piece.profile(tau), strict=True):
                        o[m, axis] = val
        return tuple(out)  # type: ignore[return-value]

    def times(self, dt_s: float) -> np.ndarray:
        """Sample times 0, dt, 2 dt, ... up to and including the duration."""
        dt_s = check_positive("dt", dt_s)
        check_sample_count(self.duration_s, dt_s)  # before allocating (bounded memory)
        n = int(np.floor(self.duration_s / dt_s + 1e-9))
        t = np.arange(n + 1) * dt_s
        if self.duration_s - t[-1] > 1e-9 * max(1.0, self.duration_s):
            t = np.append(t, self.duration_s)
        return t

"""A reference trajectory: a path + a planner, sampled at any time (vectorised).

``method`` is ``"unplanned"`` (the given path itself, velocity jumps at the vertices) or one of
the rest-to-rest profiles of :mod:`ucpr_gym.planning.profiles` (``"quintic"``, ``"cycloid"``,
``"double_s"``), applied per axis between that axis's knots (:meth:`Path.knot_times_s`).
``speed`` time-scales the loop: speed 2 runs it in half the time.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ucpr_gym.planning.paths import Path
from ucpr_gym.planning.profiles import PROFILES, make_profile
from ucpr_gym.validation import check_positive, check_sample_count, check_times

__all__ = ["METHODS", "AxisSegment", "Reference"]

METHODS = ("unplanned", *PROFILES)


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
        method: "unplanned", "quintic", "cycloid" or "double_s".
        speed: time-scale factor > 0.
    """

    path: Path
    method: str = "quintic"
    speed: float = 1.0
    _scaled: Path = field(init=False, repr=False, compare=False)
    _segments: tuple[tuple[AxisSegment, ...], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"unknown method {self.method!r}; valid: {', '.join(METHODS)}")
        object.__setattr__(self, "speed", check_positive("speed", self.speed))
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
        return self._scaled.duration_s

    @property
    def scaled_path(self) -> Path:
        """The given path at this reference's speed."""
        return self._scaled

    def axis_segments(self, axis: int) -> tuple[AxisSegment, ...]:
        """The planned pieces of one axis (empty for "unplanned")."""
        if self.method == "unplanned":
            return ()
        return self._segments[axis]

    def sample(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity, acceleration and jerk at times ``t_s`` (N,), each (N, 3)."""
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        if self.method == "unplanned":
            return self._scaled.sample(t)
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

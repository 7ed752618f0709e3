"""Fifth-degree polynomial time law between two knots, eq. 23-26 (any boundary p, v, a)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from numpy.typing import ArrayLike

from ucpr_gym.planning.profiles.arrays import (
    ProfileOutput,
    finite_value,
    positive_value,
    profile_output,
    relative_times,
)


@dataclass(frozen=True)
class Quintic:
    """Fifth-degree polynomial, eq. 23-26, with boundary positions, velocities, accelerations."""

    name: ClassVar[str] = "quintic"
    p0: float
    p1: float
    duration_s: float
    v0: float = 0.0
    v1: float = 0.0
    a0: float = 0.0
    a1: float = 0.0
    coefficients: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for key in ("p0", "p1", "v0", "v1", "a0", "a1"):
            object.__setattr__(self, key, finite_value(key, getattr(self, key)))
        dt = positive_value("duration_s", self.duration_s)
        object.__setattr__(self, "duration_s", dt)
        dp, v0, v1, a0, a1 = self.p1 - self.p0, self.v0, self.v1, self.a0, self.a1
        s3 = (20 * dp - (8 * v1 + 12 * v0) * dt - (3 * a0 - a1) * dt**2) / (2 * dt**3)
        s4 = (-30 * dp + (14 * v1 + 16 * v0) * dt + (3 * a0 - 2 * a1) * dt**2) / (2 * dt**4)
        s5 = (12 * dp - 6 * (v1 + v0) * dt + (a1 - a0) * dt**2) / (2 * dt**5)
        object.__setattr__(self, "coefficients", (self.p0, v0, 0.5 * a0, s3, s4, s5))

    def __call__(self, t: ArrayLike) -> ProfileOutput:
        """Evaluate p, v, a, j (eq. 23-25 and the derivative of eq. 25) at relative times t."""
        s = relative_times(t, self.duration_s)
        c0, c1, c2, c3, c4, c5 = self.coefficients
        p = c0 + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * c5))))
        v = c1 + s * (2 * c2 + s * (3 * c3 + s * (4 * c4 + s * 5 * c5)))
        a = 2 * c2 + s * (6 * c3 + s * (12 * c4 + s * 20 * c5))
        j = 6 * c3 + s * (24 * c4 + s * 60 * c5)
        return profile_output(p, v, a, j)

"""Rest-to-rest cycloid time law between two knots, eq. 27-29."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from ucpr_gym.planning.profiles.arrays import (
    ProfileOutput,
    finite_value,
    positive_value,
    profile_output,
    relative_times,
)


@dataclass(frozen=True)
class Cycloid:
    """Rest-to-rest cycloid, eq. 27-29."""

    name: ClassVar[str] = "cycloid"
    p0: float
    p1: float
    duration_s: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "p0", finite_value("p0", self.p0))
        object.__setattr__(self, "p1", finite_value("p1", self.p1))
        object.__setattr__(self, "duration_s", positive_value("duration_s", self.duration_s))

    def __call__(self, t: ArrayLike) -> ProfileOutput:
        """Evaluate p, v, a, j (eq. 27-29 and the derivative of eq. 29) at relative times t."""
        s = relative_times(t, self.duration_s)
        dt, df = self.duration_s, self.p1 - self.p0
        w = 2.0 * np.pi / dt
        p = df * (s / dt - np.sin(w * s) / (2.0 * np.pi)) + self.p0
        v = df / dt * (1.0 - np.cos(w * s))
        a = w * df / dt * np.sin(w * s)
        j = w * w * df / dt * np.cos(w * s)
        return profile_output(p, v, a, j)

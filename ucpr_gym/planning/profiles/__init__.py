"""1-D time laws between two knots (paper §4.1-4.3).

Every profile has ``p0``, ``p1``, ``duration_s`` and a class-level ``name``, and is called with
times relative to its start, ``profile(t) -> (p, v, a, j)`` (float64 arrays of ``t``'s shape).

- :class:`Quintic`: fifth-degree polynomial, eq. 23-26 (any boundary p, v, a); jerk = d/dt eq. 25.
- :class:`Cycloid`: cycloid, eq. 27-29 (rest to rest); jerk = d/dt eq. 29.
- :class:`DoubleS`: seven-phase double-S velocity curve, eq. 30-47. The constructor gives the
  paper's fixed-ratio law (eq. 31-33 with b, c); :meth:`DoubleS.from_limits` gives the shortest
  double-S under v/a/j limits with boundary velocities (Biagiotti & Melchiorri, §3.4), with the
  exact peak velocity found by ``brentq``. Both use the sign conversion of eq. 45-47.
"""

from __future__ import annotations

from collections.abc import Callable

from ucpr_gym.planning.profiles.arrays import FloatArray, ProfileOutput
from ucpr_gym.planning.profiles.cycloid import Cycloid
from ucpr_gym.planning.profiles.double_s import DoubleS
from ucpr_gym.planning.profiles.quintic import Quintic

__all__ = [
    "PROFILES",
    "Cycloid",
    "DoubleS",
    "FloatArray",
    "Profile",
    "ProfileOutput",
    "Quintic",
    "make_profile",
]


Profile = Quintic | Cycloid | DoubleS

PROFILES: dict[str, Callable[[float, float, float], Profile]] = {
    "quintic": lambda p0, p1, duration_s: Quintic(p0, p1, duration_s),
    "cycloid": lambda p0, p1, duration_s: Cycloid(p0, p1, duration_s),
    "double_s": lambda p0, p1, duration_s: DoubleS(p0, p1, duration_s),
}


def make_profile(name: str, p0: float, p1: float, duration_s: float) -> Profile:
    """Rest-to-rest profile by name with the paper's defaults.

    Raises:
        ValueError: for an unknown name (the message lists the valid ones) or bad inputs.
    """
    if name not in PROFILES:
        raise ValueError(f"unknown profile {name!r}; valid names: {sorted(PROFILES)}")
    return PROFILES[name](p0, p1, duration_s)

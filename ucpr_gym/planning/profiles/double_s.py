"""Seven-phase double-S velocity curve between two knots, eq. 30-47.

The constructor gives the paper's fixed-ratio law (eq. 31-33 with b, c);
:meth:`DoubleS.from_limits` gives the shortest double-S under v/a/j limits with boundary
velocities (Biagiotti & Melchiorri, §3.4), with the exact peak velocity found by ``brentq``.
Both use the sign conversion of eq. 45-47.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq

from ucpr_gym.planning.profiles.arrays import (
    FloatArray,
    ProfileOutput,
    finite_value,
    positive_value,
    profile_output,
    relative_times,
)


class _PiecewiseCubic:
    """Constant-jerk phases (eq. 41-44 in general form) from durations, jerks and initial state."""

    __slots__ = ("durations", "jerks", "starts", "states")

    def __init__(
        self, durations: list[float], jerks: list[float], p0: float, v0: float, a0: float = 0.0
    ) -> None:
        self.durations = np.asarray(durations, dtype=np.float64)
        self.jerks = np.where(self.durations > 0.0, np.asarray(jerks, dtype=np.float64), 0.0)
        self.starts = np.concatenate(([0.0], np.cumsum(self.durations)[:-1]))
        self.states = np.empty((len(self.durations), 3))  # rows: (p, v, a) at each phase start
        p, v, a = p0, v0, a0
        for k, (tau, jk) in enumerate(zip(self.durations, self.jerks, strict=True)):
            self.states[k] = p, v, a
            p, v, a = (
                p + v * tau + a * tau**2 / 2 + jk * tau**3 / 6,
                v + a * tau + jk * tau**2 / 2,
                a + jk * tau,
            )

    def __call__(self, s: FloatArray) -> ProfileOutput:
        k = np.clip(np.searchsorted(self.starts, s, side="right") - 1, 0, len(self.starts) - 1)
        d = s - self.starts[k]
        p, v, a = self.states[k, 0], self.states[k, 1], self.states[k, 2]
        j = self.jerks[k]
        return (
            p + d * (v + d * (a / 2 + d * j / 6)),
            v + d * (a + d * j / 2),
            a + d * j,
            np.asarray(j, dtype=np.float64),
        )


def _transition(dv: float, a_max: float, j_max: float) -> tuple[float, float, float]:
    """Jerk-limited velocity change by dv >= 0 from and to a = 0: (T_j, T_a, peak |a|)."""
    if dv * j_max >= a_max * a_max:  # a_max is reached
        t_j = a_max / j_max
        return t_j, t_j + dv / a_max, a_max
    t_j = math.sqrt(dv / j_max)
    return t_j, 2.0 * t_j, j_max * t_j


def _displacement(v0: float, v_lim: float, v1: float, a_max: float, j_max: float) -> float:
    """Displacement of the acceleration (v0 -> v_lim) plus deceleration (v_lim -> v1) phases."""
    t_a = _transition(v_lim - v0, a_max, j_max)[1]
    t_d = _transition(v_lim - v1, a_max, j_max)[1]
    return 0.5 * (v0 + v_lim) * t_a + 0.5 * (v_lim + v1) * t_d


class DoubleS:
    """Seven-phase double-S profile, eq. 30-47.

    ``DoubleS(p0, p1, duration_s, b, c)`` is the paper's rest-to-rest law with eq. 31-33 and phase
    durations tau1=tau3=tau5=tau7=c*b*T, tau2=tau6=(1-2c)*b*T, tau4=(1-2b)*T. Use
    :meth:`from_limits` for the shortest double-S under velocity/acceleration/jerk limits.
    """

    name: ClassVar[str] = "double_s"
    __slots__ = ("_p0", "_p1", "_v0", "_v1", "_b", "_c", "_eps", "_curve", "_peaks", "_duration")

    def __init__(
        self, p0: float, p1: float, duration_s: float, b: float = 1 / 3, c: float = 1 / 4
    ) -> None:
        p0, p1 = finite_value("p0", p0), finite_value("p1", p1)
        dt = positive_value("duration_s", duration_s)
        for key, val in (("b", b), ("c", c)):
            if not 0.0 < finite_value(key, val) <= 0.5:
                raise ValueError(f"{key} must be in (0, 1/2], got {val!r}")
        b, c = float(b), float(c)
        # Eq. 45 with eps = sign(p1 - p0): the paper's sign(g0_hat - g7_hat) would map a forward
        # move onto g7 < g0, but the g7 > g0 formulas need the converted move to be forward.
        eps = 1.0 if p1 >= p0 else -1.0
        dg = eps * (p1 - p0)
        v_max = dg / ((1 - b) * dt)  # eq. 31
        a_max = dg / (b * (1 - b) * (1 - c) * dt**2)  # eq. 32
        j_max = dg / (b**2 * c * (1 - b) * (1 - c) * dt**3)  # eq. 33
        t1, t2 = c * b * dt, (1 - 2 * c) * b * dt
        durations = [t1, t2, t1, (1 - 2 * b) * dt, t1, t2, t1]
        jerks = [j_max, 0.0, -j_max, 0.0, -j_max, 0.0, j_max]  # eq. 44
        self._setup(p0, p1, 0.0, 0.0, b, c, eps, durations, jerks, (v_max, a_max, j_max))
        self._duration = dt

    def _setup(
        self,
        p0: float,
        p1: float,
        v0: float,
        v1: float,
        b: float | None,
        c: float | None,
        eps: float,
        durations: list[float],
        jerks: list[float],
        peaks: tuple[float, float, float],
    ) -> None:
        self._p0, self._p1, self._v0, self._v1, self._b, self._c = p0, p1, v0, v1, b, c
        self._eps = eps
        self._curve = _PiecewiseCubic(durations, jerks, eps * p0, eps * v0)
        self._duration = math.fsum(durations)
        self._peaks = tuple(eps * x for x in peaks)  # eq. 47: back to the original direction

    @classmethod
    def from_limits(
        cls,
        p0: float,
        p1: float,
        v_max: float,
        a_max: float,
        j_max: float,
        v0: float = 0.0,
        v1: float = 0.0,
    ) -> DoubleS:
        """Shortest double-S from (p0, v0, a=0) to (p1, v1, a=0) under |v|, |a|, |j| limits.

        Raises:
            ValueError: for non-finite inputs, non-positive limits, |v0| or |v1| > v_max, or a
                displacement too short to change velocity from v0 to v1 without overshoot.
        """
        p0, p1 = finite_value("p0", p0), finite_value("p1", p1)
        v0, v1 = finite_value("v0", v0), finite_value("v1", v1)
        vh, ah, jh = (
            positive_value(k, x) for k, x in (("v_max", v_max), ("a_max", a_max), ("j_max", j_max))
        )
        for key, val in (("v0", v0), ("v1", v1)):
            if abs(val) > vh:
                raise ValueError(f"|{key}|={abs(val)!r} exceeds v_max={vh!r}")
        if p1 != p0:
            eps = 1.0 if p1 > p0 else -1.0  # see the note on eq. 45 in __init__
        else:  # no displacement: the direction in which the move is feasible
            eps = 1.0 if v0 + v1 <= 0.0 else -1.0
        # Eq. 46 with v_min = -v_max, a_min = -a_max, j_min = -j_max.
        vm = (eps + 1) / 2 * vh + (eps - 1) / 2 * -vh
        am = (eps + 1) / 2 * ah + (eps - 1) / 2 * -ah
        jm = (eps + 1) / 2 * jh + (eps - 1) / 2 * -jh
        g0, g7, w0, w1 = eps * p0, eps * p1, eps * v0, eps * v1  # eq. 45
        dg = g7 - g0
        # Feasibility (Biagiotti & Melchiorri eq. 3.17-3.18): one transition from w0 to w1.
        tj_star = min(math.sqrt(abs(w1 - w0) / jm), am / jm)
        if tj_star == am / jm:
            d_min = 0.5 * (w0 + w1) * (tj_star + abs(w1 - w0) / am)
        else:
            d_min = tj_star * (w0 + w1)
        tol = 1e-12 * max(1.0, abs(dg), abs(d_min))
        if dg < d_min - tol:
            raise ValueError(
                f"displacement |p1-p0|={abs(p1 - p0)!r} is too short to go from v0={v0!r} to "
                f"v1={v1!r} without overshoot (needs {d_min!r} under a_max={ah!r}, j_max={jh!r})"
            )
        v_lo = max(w0, w1)
        if dg <= d_min + tol:
            v_lim = v_lo
        elif _displacement(w0, vm, w1, am, jm) <= dg:
            v_lim = vm  # v_max is reached
        else:  # displacement increases with the peak velocity for v_lim >= max(0, w0, w1)
            lo = max(v_lo, 0.0)
            v_lim = brentq(
                lambda x: _displacement(w0, x, w1, am, jm) - dg,
                lo,
                vm,
                xtol=1e-15 * max(vm, 1e-300),
                rtol=4 * np.finfo(float).eps,
            )
        tj1, ta, a_acc = _transition(v_lim - w0, am, jm)
        tj2, td, a_dec = _transition(v_lim - w1, am, jm)
        d_acc = 0.5 * (w0 + v_lim) * ta
        d_dec = 0.5 * (v_lim + w1) * td
        t_v = max(0.0, (dg - d_acc - d_dec) / v_lim) if v_lim > 0 else 0.0
        durations = [tj1, ta - 2 * tj1, tj1, t_v, tj2, td - 2 * tj2, tj2]
        jerks = [jm, 0.0, -jm, 0.0, -jm, 0.0, jm]
        j_reached = jm if ta + td > 0 else 0.0
        obj = cls.__new__(cls)
        obj._setup(
            p0, p1, v0, v1, None, None, eps, durations, jerks, (v_lim, max(a_acc, a_dec), j_reached)
        )
        return obj

    p0 = property(lambda self: self._p0, doc="Start position.")
    p1 = property(lambda self: self._p1, doc="End position.")
    v0 = property(lambda self: self._v0, doc="Start velocity (0 for the fixed-ratio law).")
    v1 = property(lambda self: self._v1, doc="End velocity (0 for the fixed-ratio law).")
    b = property(lambda self: self._b, doc="Acceleration-time ratio T_b/T (None if limit-driven).")
    c = property(lambda self: self._c, doc="Jerk-time ratio tau1/T_b (None if limit-driven).")

    @property
    def duration_s(self) -> float:
        """Total duration (0 only for a limit-driven profile with nothing to do)."""
        return self._duration

    @property
    def v_max(self) -> float:
        """Peak (cruise) velocity, signed in the direction of motion."""
        return self._peaks[0]

    @property
    def a_max(self) -> float:
        """Peak acceleration reached, signed in the direction of motion."""
        return self._peaks[1]

    @property
    def j_max(self) -> float:
        """Jerk magnitude used, signed in the direction of motion."""
        return self._peaks[2]

    @property
    def phase_durations_s(self) -> tuple[float, ...]:
        """Durations tau1..tau7 of the seven constant-jerk phases."""
        return tuple(float(x) for x in self._curve.durations)

    def __call__(self, t: ArrayLike) -> ProfileOutput:
        """Evaluate p, v, a, j (eq. 41-44, converted back with eq. 47) at relative times t."""
        s = relative_times(t, self.duration_s)
        p, v, a, j = self._curve(s)
        e = self._eps
        return profile_output(e * p, e * v, e * a, e * j)

    def __repr__(self) -> str:
        kind = (
            f"b={self._b!r}, c={self._c!r}"
            if self._b is not None
            else (f"v0={self._v0!r}, v1={self._v1!r}, limit-driven")
        )
        return f"DoubleS(p0={self._p0!r}, p1={self._p1!r}, duration_s={self.duration_s!r}, {kind})"

"""The path by arc length and the constraints of its time-optimal timing (see :mod:`topp`).

With s the arc length, every limit is linear in (u, x) = (s̈, ṡ²) for this point-mass robot:

- cable tensions ``T = U⁻¹ m_e (p'(s) u + p''(s) x + g e_z)`` in [T_min + margin, T_max]
  (inverse dynamics with the masts at a fixed state, nominal by default);
- winch drum acceleration ``l̈ = a_l(s) u + b_l(s) x`` within ±accel_max, and drum speed
  ``|l'(s)| ṡ ≤ rate_max`` (a bound on x), both from :func:`~.cable_rates.cable_rates`;
- optionally the end-effector speed ``ṡ ≤ v_max`` (|p'(s)| = 1) and per-axis acceleration
  ``|p̈_i| ≤ a_max``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ucpr_gym.checks import check_positive
from ucpr_gym.model.dynamics import solve_tensions
from ucpr_gym.model.kinematics import make_q
from ucpr_gym.params import RobotParams
from ucpr_gym.planning.paths.segments import ArcSegment, PiecewisePath
from ucpr_gym.planning.timing.cable_rates import cable_rates

__all__ = [
    "CONSTRAINT_NAMES",
    "ArcLengthPath",
    "ToppInfeasibleError",
    "ToppLimits",
    "grid_rows",
    "row_names",
]

# The timing uses this fraction of the winch limits and of T_max (and T_min + margin) so that
# the grid's interpolation between its points cannot cross the robot's own limits.
LIMIT_FRACTION = 0.999

CONSTRAINT_NAMES = ("T_max", "T_min", "winch accel", "winch speed", "EE accel", "EE speed")


def _segment_length(seg) -> float:
    if isinstance(seg, ArcSegment):
        return seg.radius_m * seg.angle_rad
    return float(np.linalg.norm(np.subtract(seg.end_m, seg.start_m)))


class ArcLengthPath:
    """The given path as a function of arc length s (dwells, of zero length, are dropped).

    ``path(s, order)`` gives p, dp/ds or d²p/ds² (order 0..3), shape (N, 3) (or (3,) for a
    scalar s); ``segment`` (N,) optionally forces the segment used at each s (at a vertex the
    segment that starts there is used otherwise).
    """

    def __init__(self, path: PiecewisePath):
        self.path = path
        self.seg_ids = [k for k, s in enumerate(path.segments) if _segment_length(s) > 0]
        if not self.seg_ids:
            raise ValueError(f"path {path.name!r} has zero length: nothing to time")
        lengths = np.array([_segment_length(path.segments[k]) for k in self.seg_ids])
        self.starts_s = np.concatenate([[0.0], np.cumsum(lengths)])
        self.speeds = lengths / np.array([path.segments[k].duration_s for k in self.seg_ids])
        self.dof = 3

    @property
    def length_m(self) -> float:
        return float(self.starts_s[-1])

    @property
    def path_interval(self) -> np.ndarray:
        return np.array([0.0, self.length_m])

    def segment_at(self, s: np.ndarray) -> np.ndarray:
        """Index (into ``seg_ids``) of the segment run at arc lengths s."""
        k = np.searchsorted(self.starts_s, s, side="right") - 1
        return np.clip(k, 0, len(self.seg_ids) - 1)

    def __call__(self, s, order: int = 0, segment: np.ndarray | None = None) -> np.ndarray:
        scalar = np.ndim(s) == 0
        s = np.atleast_1d(np.asarray(s, dtype=float))
        k = self.segment_at(s) if segment is None else np.asarray(segment)
        out = np.empty((s.size, 3))
        for i in np.unique(k):
            m = k == i
            seg = self.path.segments[self.seg_ids[i]]
            tau = np.clip((s[m] - self.starts_s[i]) / self.speeds[i], 0.0, seg.duration_s)
            out[m] = seg.evaluate(tau)[order] / self.speeds[i] ** order
        return out[0] if scalar else out

    def corners(self) -> np.ndarray:
        """Arc lengths where the direction jumps (plus both ends): the pieces' boundaries."""
        inner = self.starts_s[1:-1]
        before = self(inner, 1, np.arange(len(inner)))
        after = self(inner, 1, np.arange(1, len(inner) + 1))
        smooth = np.linalg.norm(after - before, axis=1) <= 1e-9
        return np.concatenate([[0.0], inner[~smooth], [self.length_m]])


@dataclass(frozen=True)
class ToppLimits:
    """Limits of the time-optimal timing beyond the robot file.

    Attributes:
        tension_margin_n: tensions stay ≥ T_min + margin (> 0).
        ee_speed_max_m_s: optional end-effector speed limit.
        ee_accel_max_m_s2: optional per-axis end-effector acceleration limit.
        mast_angle_rad, mast_height_m: the fixed mast offsets (default nominal, zeros).
    """

    tension_margin_n: float = 0.5
    ee_speed_max_m_s: float | None = None
    ee_accel_max_m_s2: float | None = None
    mast_angle_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mast_height_m: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        check_positive("tension margin (N)", self.tension_margin_n)
        for name in ("ee_speed_max_m_s", "ee_accel_max_m_s2"):
            if getattr(self, name) is not None:
                check_positive(name, getattr(self, name))


class ToppInfeasibleError(ValueError):
    """No timing of the path meets the limits (even at rest somewhere).

    Attributes:
        s_m: arc length of the first point without any feasible ṡ.
        point_m: that point.
        segment: 1-based index of its given segment.
    """

    def __init__(self, s_m: float, point_m: np.ndarray, segment: int, why: str):
        self.s_m, self.point_m, self.segment = s_m, point_m, segment
        p = ", ".join(f"{v:.4g}" for v in point_m)
        super().__init__(
            f"no feasible timing: the path leaves the feasible workspace at s={s_m:.4g} m "
            f"(segment {segment}, point ({p}) m): {why}"
        )


def grid_rows(
    robot: RobotParams,
    apath: ArcLengthPath,
    s: np.ndarray,
    limits: ToppLimits,
    segment: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Constraint rows ``a u + b x + c ≤ g`` (N, m) and the bound ``x ≤ x_max`` (N,) at s.

    Rows in order: T_i ≤ T_max (3), −T_i ≤ −(T_min + margin) (3), ±l̈_i ≤ accel_max (6), and
    with an end-effector acceleration limit ±p̈_i ≤ a_max (6). Returns (a, b, c, g, x_max) and
    the row names via :func:`row_names`.
    """
    p, dp, ddp = (apath(s, k, segment) for k in range(3))
    ang, hgt = np.asarray(limits.mast_angle_rad), np.asarray(limits.mast_height_m)
    q = make_q(p, ang, hgt)

    def tension(acc):
        qdd = np.zeros_like(q)
        qdd[:, :3] = acc
        return solve_tensions(robot, q, qdd)

    c_t = tension(np.zeros_like(p))
    a_t, b_t = tension(dp) - c_t, tension(ddp) - c_t
    zeros = np.zeros_like(p)
    a_l = cable_rates(robot, p, zeros, dp)[2]  # l̈ per unit s̈
    rate, b_l = cable_rates(robot, p, dp, ddp)[1:]  # l̇ per unit ṡ, l̈ per unit ṡ²
    cab = robot.cable
    lo, hi = cab.tension_min_n + limits.tension_margin_n, LIMIT_FRACTION * cab.tension_max_n
    amax = LIMIT_FRACTION * robot.winch.accel_max_m_s2
    vmax = LIMIT_FRACTION * robot.winch.rate_max_m_s
    a = [a_t, -a_t, a_l, -a_l]
    b = [b_t, -b_t, b_l, -b_l]
    c = [c_t, -c_t, zeros, zeros]
    g = [np.full_like(p, hi), np.full_like(p, -lo), np.full_like(p, amax), np.full_like(p, amax)]
    if limits.ee_accel_max_m_s2 is not None:
        a += [dp, -dp]
        b += [ddp, -ddp]
        c += [zeros, zeros]
        g += [np.full_like(p, LIMIT_FRACTION * limits.ee_accel_max_m_s2)] * 2
    with np.errstate(divide="ignore"):
        x_max = np.min((vmax / np.abs(rate)) ** 2, axis=1)
    if limits.ee_speed_max_m_s is not None:
        x_max = np.minimum(x_max, (LIMIT_FRACTION * limits.ee_speed_max_m_s) ** 2)  # |p'| = 1
    cat = [np.concatenate(v, axis=1) for v in (a, b, c, g)]
    return (*cat, x_max)


def row_names(limits: ToppLimits) -> list[str]:
    """Name of each row of :func:`grid_rows` (its constraint in CONSTRAINT_NAMES)."""
    names = ["T_max"] * 3 + ["T_min"] * 3 + ["winch accel"] * 6
    if limits.ee_accel_max_m_s2 is not None:
        names += ["EE accel"] * 6
    return names

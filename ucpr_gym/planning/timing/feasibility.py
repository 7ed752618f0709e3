"""Can the robot's actuators run a planned reference? Cable tensions, winch drums, mast drives.

Checked on an internal grid of at least ``rate_hz`` samples per second (1 kHz by default, plus
every vertex time), independent of any output sample period, so a coarse ``--dt`` cannot hide a
peak between samples:

- cable tensions in [T_min, T_max] (inverse dynamics of the end-effector rows, eq. 19);
- winch drum speed |dl/dt| and acceleration |d²l/dt²| against ``robot.winch`` (the drum pays out
  the cable length; the pre-stretch correction T/EA is below 1e-3 of it for this robot);
- mast angle and height rates against ``robot.mast`` when a mast trajectory is given.

Each check also gives the **uniform speed factor** k that makes it hold: running the same
geometric plan k times faster multiplies velocities by k and accelerations by k², so tensions
become ``T_static + k²(T − T_static)``, drum speeds ``k·l̇``, drum accelerations ``k²·l̈`` and
mast rates ``k·rate``. The plan is feasible iff the smallest factor is ≥ 1; a larger factor is
head-room (the plan could run that much faster).
"""

from __future__ import annotations

import numpy as np

from ucpr_gym.checks import check_positive
from ucpr_gym.model.dynamics import solve_tensions
from ucpr_gym.model.kinematics import make_q
from ucpr_gym.params import RobotParams
from ucpr_gym.planning.timing.cable_rates import MastMotion, cable_rates
from ucpr_gym.planning.timing.feasibility_results import (
    PlanFeasibility,
    PlanInfeasibleError,
    Violation,
)

__all__ = [
    "MastMotion",
    "PlanFeasibility",
    "PlanInfeasibleError",
    "Violation",
    "cable_rates",
    "check_feasibility",
    "feasibility",
    "max_tension_rate",
]


def _breakpoints(reference) -> np.ndarray:
    """Times where a planned axis changes law: its knots and every double-S phase boundary
    (acceleration peaks sit on them, between grid points)."""
    out = [reference.scaled_path.vertex_times_s]
    for axis in range(3):
        for seg in getattr(reference, "axis_segments", lambda _: ())(axis):
            phases = getattr(seg.profile, "phase_durations_s", ())
            out.append(seg.t0_s + np.concatenate([[0.0], np.cumsum(phases)]))
    return np.clip(np.concatenate(out), 0.0, reference.duration_s)


# A check grid never exceeds this many points (bounded memory for very slow plans, whose
# smooth per-axis profiles need no 1 kHz sampling; every breakpoint is added on top).
MAX_CHECK_SAMPLES = 2_000_001


def _grid(reference, rate_hz: float) -> np.ndarray:
    n = min(
        max(int(np.ceil(min(reference.duration_s * rate_hz, 1e15))) + 1, 2001), MAX_CHECK_SAMPLES
    )
    return np.union1d(np.linspace(0.0, reference.duration_s, n), _breakpoints(reference))


def _segment_of(t: float, vertex_times_s: np.ndarray) -> int:
    k = np.searchsorted(vertex_times_s, t, side="right") - 1
    return int(np.clip(k, 0, len(vertex_times_s) - 2)) + 1


def _magnitude_check(name, unit, values, limit, power, t, vtimes) -> Violation:
    """Worst |values| (N, 3) against ``limit``; factor = (limit/|value|)^(1/power)."""
    mag = np.abs(values)
    n, k = np.unravel_index(int(np.argmax(mag)), mag.shape)
    peak = float(mag[n, k])
    factor = np.inf if peak == 0 else (limit / peak) ** (1.0 / power)
    return Violation(
        name,
        float(t[n]),
        _segment_of(t[n], vtimes),
        int(k) + 1,
        float(values[n, k]),
        limit,
        unit,
        float(factor),
    )


def feasibility(
    robot: RobotParams,
    t_s: np.ndarray,
    p_m: np.ndarray,
    v_m_s: np.ndarray,
    a_m_s2: np.ndarray,
    vertex_times_s: np.ndarray,
    masts: MastMotion | None = None,
    tension_margin_n: float = 0.0,
) -> PlanFeasibility:
    """Check sampled trajectory arrays (N,) / (N, 3) against every actuator limit.

    ``vertex_times_s`` name the given path's segments in the result. The tension range checked
    is [T_min + tension_margin_n, T_max].
    """
    t = np.asarray(t_s, dtype=float)
    vtimes = np.asarray(vertex_times_s, dtype=float)
    if tension_margin_n < 0 or not np.isfinite(tension_margin_n):
        raise ValueError(f"tension margin must be a finite number >= 0 N, got {tension_margin_n!r}")
    lo = robot.cable.tension_min_n + tension_margin_n
    hi = robot.cable.tension_max_n
    if not lo < hi:
        raise ValueError(f"tension margin {tension_margin_n!r} N leaves no range below T_max={hi}")
    ang = None if masts is None else masts.angle_rad
    hgt = None if masts is None else masts.height_m
    q = make_q(np.asarray(p_m, dtype=float), ang, hgt)
    qdd = np.zeros_like(q)
    qdd[:, :3] = a_m_s2
    tension = solve_tensions(robot, q, qdd)
    static = solve_tensions(robot, q, np.zeros_like(q))
    dyn = tension - static
    with np.errstate(divide="ignore", invalid="ignore"):
        k2 = np.where(dyn < 0, (static - lo) / -dyn, np.where(dyn > 0, (hi - static) / dyn, np.inf))
    outside = (static < lo) | (static > hi)
    k2 = np.where(outside, 0.0, k2)
    n, c = np.unravel_index(int(np.argmin(k2)), k2.shape)
    value = float(tension[n, c])
    bound = lo if (dyn[n, c] < 0 or static[n, c] < lo) else hi
    if outside[n, c]:  # report the tension at rest, the one no slow-down changes
        value = float(static[n, c])
        bound = lo if value < lo else hi
    if np.isinf(k2[n, c]):  # nothing moves the tensions: report the tightest static one
        m = np.minimum(tension - lo, hi - tension)
        n, c = np.unravel_index(int(np.argmin(m)), m.shape)
        value = float(tension[n, c])
        bound = lo if value - lo < hi - value else hi
    checks = [
        Violation(
            "cable tension",
            float(t[n]),
            _segment_of(t[n], vtimes),
            int(c) + 1,
            value,
            bound,
            "N",
            float(np.sqrt(k2[n, c])),
        )
    ]
    _, l_dot, l_ddot = cable_rates(robot, p_m, v_m_s, a_m_s2, masts)
    w = robot.winch
    checks.append(_magnitude_check("winch speed", "m/s", l_dot, w.rate_max_m_s, 1, t, vtimes))
    checks.append(
        _magnitude_check("winch acceleration", "m/s²", l_ddot, w.accel_max_m_s2, 2, t, vtimes)
    )
    if masts is not None:
        m = robot.mast
        checks.append(
            _magnitude_check(
                "mast angle rate",
                "rad/s",
                masts.angle_rate_rad_s,
                m.angle_rate_max_rad_s,
                1,
                t,
                vtimes,
            )
        )
        checks.append(
            _magnitude_check(
                "mast height rate",
                "m/s",
                masts.height_rate_m_s,
                m.height_rate_max_m_s,
                1,
                t,
                vtimes,
            )
        )
    checks.sort(key=lambda v: v.speed_factor)
    return PlanFeasibility(tuple(checks), checks[0].speed_factor, int(t.size))


def check_feasibility(
    reference,
    robot: RobotParams,
    rate_hz: float = 1000.0,
    masts=None,
    tension_margin_n: float = 0.0,
) -> PlanFeasibility:
    """Check a :class:`~ucpr_gym.planning.paths.reference.Reference` (or any object with
    ``duration_s``, ``scaled_path`` and ``sample``) on a ``rate_hz`` grid.

    ``masts`` is an optional callable ``t -> MastMotion`` on the same clock.

    Raises:
        PlanInfeasibleError: some limit is exceeded; the fields name the worst violation.
    """
    rate_hz = check_positive("check rate (Hz)", rate_hz)
    vtimes = reference.scaled_path.vertex_times_s
    t = _grid(reference, rate_hz)
    p, v, a, _ = reference.sample(t)
    motion = None if masts is None else masts(t)
    result = feasibility(robot, t, p, v, a, vtimes, motion, tension_margin_n)
    if not result.feasible:
        raise PlanInfeasibleError(result, getattr(reference, "speed", 1.0))
    return result


def max_tension_rate(
    reference, robot: RobotParams, rate_hz: float = 1000.0, masts=None
) -> tuple[float, float]:
    """Largest |dT/dt| (N/s) of the inverse-dynamics tensions and when, by differences on a
    uniform ``rate_hz`` grid (masts nominal, or ``masts(t) -> MastMotion``). A tension jump ΔT
    reads as ΔT · rate_hz."""
    rate_hz = check_positive("rate (Hz)", rate_hz)
    n = max(int(np.ceil(reference.duration_s * rate_hz)), 2)
    t = np.linspace(0.0, reference.duration_s, n + 1)
    p, _, a, _ = reference.sample(t)
    m = None if masts is None else masts(t)
    q = make_q(p) if m is None else make_q(p, m.angle_rad, m.height_m)
    qdd = np.zeros_like(q)
    qdd[:, :3] = a
    rate = np.abs(np.diff(solve_tensions(robot, q, qdd), axis=0)) / np.diff(t)[:, None]
    k = int(np.argmax(rate.max(axis=1)))
    return float(rate[k].max()), float(0.5 * (t[k] + t[k + 1]))

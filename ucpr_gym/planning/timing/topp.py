"""Time-optimal timing of the given geometric path (TOPP-RA, with the ``toppra`` library).

The path is re-parameterised by arc length s and split at its corners (vertices where the
direction jumps: the end-effector must stop there). On each smooth piece toppra's reachability
algorithm finds the fastest ṡ(s) under the constraints of :mod:`topp_constraints` (tensions,
winch drum speed and acceleration, optional end-effector limits), discretised with toppra's
"interpolation" scheme (each constraint holds at both ends of every grid interval).

Between grid points s̈ is constant (toppra's model): the timing is bang-bang, so s̈ and the
tensions jump at the grid points where the active constraint switches; the plan's tension rate
is bounded only by the grid (see ``ucpr plan --method topp``'s report). Importing this module
needs the ``topp`` extra (``pip install ucpr_gym[topp]``): callers that must work without it
import it lazily (:class:`~ucpr_gym.planning.paths.reference.Reference`, ``ucpr plan``).

``time_optimal(path, robot)`` returns a :class:`ToppPlan`: a reference with the interface of
:class:`~ucpr_gym.planning.paths.reference.Reference` (``duration_s``, ``sample``, ``times``,
``scaled_path``, ``speed``), where ``speed`` is a fraction of the time-optimal speed.
"""

from __future__ import annotations

import numpy as np
import toppra
from toppra.constraint import DiscretizationType, LinearConstraint
from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate
from toppra.interpolator import AbstractGeometricPath

from ucpr_gym.checks import check_positive, check_times
from ucpr_gym.params import RobotParams
from ucpr_gym.planning.paths.segments import PiecewisePath
from ucpr_gym.planning.timing.cable_rates import cable_rates
from ucpr_gym.planning.timing.topp_constraints import (
    LIMIT_FRACTION,
    ArcLengthPath,
    ToppInfeasibleError,
    ToppLimits,
    grid_rows,
    row_names,
)

__all__ = ["ToppPlan", "time_optimal"]

_X_CAP = 1e8  # stands for "no bound on ṡ²" (toppra needs finite bounds)
_ACTIVE_TOL = 1e-3  # a constraint is active where its slack is below 0.1 % of its range


class _UcprConstraint(LinearConstraint):
    """The robot's rows of :func:`~.topp_constraints.grid_rows` on one piece starting at arc
    length ``s0`` (toppra's "interpolation" discretisation)."""

    def __init__(self, robot: RobotParams, apath: ArcLengthPath, limits: ToppLimits, s0: float):
        super().__init__()
        self.dof = 3
        self.identical = True
        self.set_discretization_type(DiscretizationType.Interpolation)
        self._format_string = "    UCPR tensions, winch speed/acceleration\n"
        self._robot, self._apath, self._limits, self._s0 = robot, apath, limits, s0

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        a, b, c, g, x_max = grid_rows(
            self._robot, self._apath, self._s0 + np.asarray(gridpoints), self._limits
        )
        f = np.eye(a.shape[1])
        xbound = np.column_stack([np.zeros(len(x_max)), np.minimum(x_max, _X_CAP)])
        # toppra's parameter order is (a, b, c, F, g, ubound, xbound); the helper passes
        # its last two arguments through in place.
        return canlinear_colloc_to_interpolate(
            a, b, c, f, g[0], None, xbound, gridpoints, identical=True
        )


class _Piece(AbstractGeometricPath):
    """The arc-length path between ``s0`` and ``s1`` as toppra's geometric path (from 0)."""

    dof = 3

    def __init__(self, apath: ArcLengthPath, s0: float, s1: float):
        self._apath, self._s0 = apath, s0
        self._interval = np.array([0.0, s1 - s0])

    @property
    def path_interval(self) -> np.ndarray:
        return self._interval

    def __call__(self, path_positions, order: int = 0):
        return self._apath(self._s0 + np.asarray(path_positions, dtype=float), order)


def _grid(apath: ArcLengthPath, n_grid: int) -> np.ndarray:
    """Grid over the whole arc length with every vertex on it, ≥ 8 intervals per segment."""
    starts = apath.starts_s
    ds = apath.length_m / n_grid
    parts = [
        np.linspace(a, b, max(8, int(np.ceil((b - a) / ds))) + 1)[:-1]
        for a, b in zip(starts[:-1], starts[1:], strict=True)
    ]
    return np.concatenate([*parts, [apath.length_m]])


def _why_infeasible(robot, apath, limits, s_bad) -> ToppInfeasibleError:
    a, b, c, g, _ = grid_rows(robot, apath, np.array([s_bad]), limits)
    worst = int(np.argmax(c[0] - g[0]))
    name = row_names(limits)[worst]
    lo = robot.cable.tension_min_n + limits.tension_margin_n
    cable = worst % 3 + 1
    if name in ("T_min", "T_max"):
        why = (
            f"at rest cable {cable} needs T={abs(c[0, worst]):.3f} N outside "
            f"[T_min + margin, T_max] = [{lo:g}, {robot.cable.tension_max_n:g}] N"
        )
    else:
        why = "the limits admit no motion through this point"
    seg = apath.seg_ids[int(apath.segment_at(np.array([s_bad]))[0])] + 1
    return ToppInfeasibleError(float(s_bad), apath(s_bad), seg, why)


def time_optimal(
    path: PiecewisePath,
    robot: RobotParams,
    limits: ToppLimits | None = None,
    n_grid: int = 2000,
    speed: float = 1.0,
) -> ToppPlan:
    """The shortest timing of ``path`` under the robot's limits (and ``limits``).

    Args:
        path: the given path (its own timing is ignored, only its geometry is used).
        robot: tension range and winch limits.
        limits: margin, optional end-effector limits, fixed mast state.
        n_grid: approximate number of grid intervals over the whole path.
        speed: fraction of the time-optimal speed of the returned plan (1: optimal).

    Raises:
        ToppInfeasibleError: no timing exists (the path leaves the feasible workspace); the
            error names the arc length, point and segment.
    """
    limits = ToppLimits() if limits is None else limits
    if int(n_grid) < 10:
        raise ValueError(f"n_grid must be an integer >= 10, got {n_grid!r}")
    apath = ArcLengthPath(path)
    grid = _grid(apath, int(n_grid))
    corners = apath.corners()
    a, b, c, g, _ = grid_rows(robot, apath, corners, limits)  # the plan rests at every corner
    at_rest_bad = np.flatnonzero(np.any(c > g, axis=1))
    if at_rest_bad.size:
        raise _why_infeasible(robot, apath, limits, corners[at_rest_bad[0]])
    s_all, sd_all, sd_lim_all = [grid[:1]], [np.zeros(1)], [np.zeros(1)]
    for s0, s1 in zip(corners[:-1], corners[1:], strict=True):
        local = grid[(grid >= s0) & (grid <= s1)] - s0
        algo = toppra.algorithm.TOPPRA(
            [_UcprConstraint(robot, apath, limits, s0)],
            _Piece(apath, s0, s1),
            gridpoints=local,
            solver_wrapper="seidel",
        )
        x_sets = algo.compute_feasible_sets()
        bad = np.flatnonzero(np.isnan(x_sets).any(axis=1))
        if bad.size:
            raise _why_infeasible(robot, apath, limits, s0 + local[bad[0]])
        _, sd, _ = algo.compute_parameterization(0.0, 0.0)
        if sd is None or np.any(~np.isfinite(sd)):
            raise _why_infeasible(robot, apath, limits, s0 + local[len(local) // 2])
        s_all.append(s0 + local[1:])
        sd_all.append(np.maximum(np.asarray(sd, dtype=float)[1:], 0.0))
        sd_lim_all.append(np.sqrt(np.maximum(x_sets[1:, 1], 0.0)))
    return ToppPlan(
        path,
        robot,
        limits,
        np.concatenate(s_all),
        np.concatenate(sd_all),
        np.concatenate(sd_lim_all),
        speed,
    )


class ToppPlan:
    """A time-optimal timing s(t) of a path: bang-bang s̈ between the grid points.

    Attributes:
        path: the given path; ``method`` is "topp".
        s_m, sd_m_s, sd_limit_m_s: grid arc lengths, the optimal ṡ there and the largest
            feasible ṡ there (the limit curve), at the optimal clock.
        t_nodes_s: optimal times at the grid points.
        speed: fraction of the optimal speed (durations are divided by it).
        smoothing: (window_s, slow-down factor) when made by :func:`topp_smooth.smooth`.
    """

    method = "topp"

    def __init__(self, path, robot, limits, s_m, sd_m_s, sd_limit_m_s, speed=1.0, smoothing=None):
        self.path, self.robot, self.limits = path, robot, limits
        self.smoothing = smoothing
        self.speed = check_positive("speed", speed)
        self.apath = ArcLengthPath(path)
        self.s_m, self.sd_m_s, self.sd_limit_m_s = s_m, sd_m_s, sd_limit_m_s
        ds = np.diff(s_m)
        dt = 2.0 * ds / np.maximum(sd_m_s[:-1] + sd_m_s[1:], 1e-300)
        self.t_nodes_s = np.concatenate([[0.0], np.cumsum(dt)])
        self._u = (sd_m_s[1:] ** 2 - sd_m_s[:-1] ** 2) / (2.0 * ds)
        self._seg = self.apath.segment_at(0.5 * (s_m[1:] + s_m[:-1]))

    def at_speed(self, speed: float) -> ToppPlan:
        """The same plan run at another fraction of the optimal speed."""
        return ToppPlan(
            self.path,
            self.robot,
            self.limits,
            self.s_m,
            self.sd_m_s,
            self.sd_limit_m_s,
            speed,
            self.smoothing,
        )

    @property
    def optimal_duration_s(self) -> float:
        return float(self.t_nodes_s[-1])

    @property
    def duration_s(self) -> float:
        return self.optimal_duration_s / self.speed

    @property
    def scaled_path(self) -> PiecewisePath:
        """The given path with each segment's duration as run by this plan (dwells: ~0)."""
        arrive = np.interp(self.apath.starts_s, self.s_m, self.t_nodes_s) / self.speed
        durations = np.full(len(self.path.segments), 1e-12)
        durations[self.apath.seg_ids] = np.maximum(np.diff(arrive), 1e-12)
        segs = tuple(
            type(s)(**{**s.__dict__, "duration_s": float(d)})
            for s, d in zip(self.path.segments, durations, strict=True)
        )
        return PiecewisePath(self.path.name, segs)

    def path_state(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """s, ṡ, s̈ at times ``t_s`` (this plan's clock) and the grid interval of each."""
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        check_times(t, self.duration_s)
        k = self.speed
        to = np.clip(t * k, 0.0, self.optimal_duration_s)
        i = np.clip(np.searchsorted(self.t_nodes_s, to, side="right") - 1, 0, len(self._u) - 1)
        tau = to - self.t_nodes_s[i]
        s = self.s_m[i] + self.sd_m_s[i] * tau + 0.5 * self._u[i] * tau**2
        s = np.clip(s, self.s_m[i], self.s_m[i + 1])
        sd = np.maximum(self.sd_m_s[i] + self._u[i] * tau, 0.0)
        return s, k * sd, k * k * self._u[i], i

    def sample(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity, acceleration and jerk at times ``t_s`` (N,), each (N, 3).

        The jerk leaves out the impulses of s⃛ at the grid points (where s̈ jumps).
        """
        s, sd, sdd, i = self.path_state(t_s)
        seg = self._seg[i]
        p, d1, d2, d3 = (self.apath(s, k, seg) for k in range(4))
        sd, sdd = sd[:, None], sdd[:, None]
        return p, d1 * sd, d1 * sdd + d2 * sd**2, d3 * sd**3 + 3.0 * d2 * sd * sdd

    def times(self, dt_s: float) -> np.ndarray:
        """Sample times 0, dt, 2 dt, ... up to and including the duration."""
        dt_s = check_positive("dt", dt_s)
        n = int(np.floor(self.duration_s / dt_s + 1e-9))
        t = np.arange(n + 1) * dt_s
        if self.duration_s - t[-1] > 1e-9 * max(1.0, self.duration_s):
            t = np.append(t, self.duration_s)
        return t

    def active_constraints(self) -> list[tuple[float, float, str]]:
        """Runs (t0, t1, name) of the constraint that limits the plan at the grid points, on
        this plan's clock ("none" where nothing is within 0.1 % of its limit)."""
        lim = self.limits
        a, b, c, g, x_max = grid_rows(self.robot, self.apath, self.s_m, lim)
        u = np.concatenate([self._u, self._u[-1:]])
        x = self.sd_m_s**2
        v = a * u[:, None] + b * x[:, None] + c
        cab = self.robot.cable
        span = np.where(
            np.array([n.startswith("T_") for n in row_names(lim)]),
            LIMIT_FRACTION * cab.tension_max_n - cab.tension_min_n - lim.tension_margin_n,
            np.abs(g[0]),
        )
        slack = (g - v) / span
        x_slack = np.where(np.isfinite(x_max), 1.0 - x / np.maximum(x_max, 1e-300), np.inf)
        names = np.array([*row_names(lim), "speed"])
        allslack = np.column_stack([slack, x_slack])
        best = np.argmin(allslack, axis=1)
        active = np.where(allslack[np.arange(len(best)), best] < _ACTIVE_TOL, names[best], "none")
        if lim.ee_speed_max_m_s is not None:  # name the speed bound by what set it
            ee_x = (LIMIT_FRACTION * lim.ee_speed_max_m_s) ** 2
            with np.errstate(divide="ignore"):
                vmax = LIMIT_FRACTION * self.robot.winch.rate_max_m_s
                winch_x = np.min((vmax / np.abs(self._rate())) ** 2, axis=1)
            ee = np.isclose(x_max, ee_x) & (ee_x < winch_x)
            active = np.where((active == "speed") & ee, "EE speed", active)
        active = np.where(active == "speed", "winch speed", active)
        t = self.t_nodes_s / self.speed
        runs, start = [], 0
        for k in range(1, len(active) + 1):
            if k == len(active) or active[k] != active[start]:
                runs.append((float(t[start]), float(t[min(k, len(t) - 1)]), str(active[start])))
                start = k
        return runs

    def _rate(self) -> np.ndarray:
        p, dp = self.apath(self.s_m, 0), self.apath(self.s_m, 1)
        return cable_rates(self.robot, p, dp, np.zeros_like(p))[1]

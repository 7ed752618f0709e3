"""Mast set-points over time: a YAML of targets, moved rest-to-rest with the quintic law.

Format (offsets from the nominal mast state, on the given path's own clock; ``ucpr plan``
divides the times by ``--speed`` like the path's)::

    waypoints:
      - {t_s: 0.0,  angle_rad: [0.0, 0.0, 0.0], height_m: [0.0, 0.0, 0.0]}
      - {t_s: 40.0, angle_rad: [0.2, 0.0, -0.1], height_m: [0.05, 0.0, 0.0]}

Between consecutive waypoints every mast coordinate moves with a rest-to-rest quintic
(:class:`~ucpr_gym.planning.profiles.Quintic`); before the first and after the last waypoint
it holds. Every target must lie inside the robot's mast travel.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ucpr_gym.checks import check_positive
from ucpr_gym.config_io import ConfigError, load_yaml
from ucpr_gym.masts.planner import MastPlanner, plan_rollout, rollout_margins
from ucpr_gym.params import RobotParams
from ucpr_gym.planning.profiles import Quintic
from ucpr_gym.planning.timing.cable_rates import MastMotion

__all__ = [
    "MastSchedule",
    "SampledMasts",
    "load_masts",
    "masts_for_obstacles",
    "masts_from_dict",
]


@dataclass(frozen=True)
class MastSchedule:
    """Waypoint times (K,) and mast offsets Δθ (K, 3) rad and ΔH (K, 3) m."""

    times_s: np.ndarray
    angle_rad: np.ndarray
    height_m: np.ndarray

    def scaled(self, speed: float) -> MastSchedule:
        """The schedule run ``speed`` times faster."""
        speed = check_positive("speed", speed)
        return MastSchedule(self.times_s / speed, self.angle_rad, self.height_m)

    def __call__(self, t_s: np.ndarray) -> MastMotion:
        """Offsets, rates and accelerations at times ``t_s`` (N,), as a MastMotion."""
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        values = np.concatenate([self.angle_rad, self.height_m], axis=1)  # (K, 6)
        out = np.zeros((3, t.size, 6))
        out[0] = values[0]
        for k in range(len(self.times_s) - 1):
            t0, t1 = self.times_s[k], self.times_s[k + 1]
            m = (t >= t0) & (t <= t1) if k == 0 else (t > t0) & (t <= t1)
            if not np.any(m):
                continue
            for c in range(6):
                p, v, a, _ = Quintic(values[k, c], values[k + 1, c], t1 - t0)(t[m] - t0)
                out[0, m, c], out[1, m, c], out[2, m, c] = p, v, a
        after = t > self.times_s[-1]
        out[0, after] = values[-1]
        return MastMotion(
            out[0, :, :3], out[1, :, :3], out[2, :, :3], out[0, :, 3:], out[1, :, 3:], out[2, :, 3:]
        )


def _vec3(value, where: str) -> np.ndarray:
    ok = isinstance(value, (list, tuple)) and len(value) == 3
    ok = ok and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    if not ok or not np.all(np.isfinite(np.asarray(value, dtype=float))):
        raise ConfigError(f"{where}: expected a list of 3 finite numbers, got {value!r}")
    return np.asarray(value, dtype=float)


def masts_from_dict(data, robot: RobotParams, source: str = "<dict>") -> MastSchedule:
    """Build and validate a schedule (strictly increasing times ≥ 0, targets inside travel)."""
    if not isinstance(data, dict) or set(data) != {"waypoints"}:
        raise ConfigError(f"{source}: expected a mapping with the single key 'waypoints'")
    raw = data["waypoints"]
    if not isinstance(raw, list) or not raw:
        raise ConfigError(f"{source}: waypoints: expected a non-empty list, got {raw!r}")
    keys = {"t_s", "angle_rad", "height_m"}
    times, angles, heights = [], [], []
    travel = {"angle_rad": robot.mast.angle_travel_rad, "height_m": robot.mast.height_travel_m}
    for k, w in enumerate(raw):
        where = f"{source}: waypoints[{k}]"
        if not isinstance(w, dict) or set(w) != keys:
            raise ConfigError(f"{where}: expected the keys {sorted(keys)}, got {w!r}")
        t = w["t_s"]
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not np.isfinite(t) or t < 0:
            raise ConfigError(f"{where}.t_s: must be a finite number >= 0, got {t!r}")
        if times and t <= times[-1]:
            raise ConfigError(f"{where}.t_s: {t!r} must be later than the previous {times[-1]!r}")
        for name, store in (("angle_rad", angles), ("height_m", heights)):
            v = _vec3(w[name], f"{where}.{name}")
            lo, hi = travel[name]
            bad = np.flatnonzero((v < lo) | (v > hi))
            if bad.size:
                i = int(bad[0])
                raise ConfigError(
                    f"{where}.{name}[{i}] = {float(v[i])!r} is outside the mast travel "
                    f"[{lo:g}, {hi:g}]"
                )
            store.append(v)
        times.append(float(t))
    return MastSchedule(np.array(times), np.array(angles), np.array(heights))


def load_masts(path: str | Path, robot: RobotParams) -> MastSchedule:
    """Load a mast schedule YAML file (see the module docstring)."""
    return masts_from_dict(load_yaml(path), robot, str(path))


class SampledMasts:
    """Mast offsets known at sample times (N,) as (N, 6) ``[Δθ1..3, ΔH1..3]``, interpolated
    linearly; rates and accelerations by central differences of the samples."""

    def __init__(self, times_s: np.ndarray, masts: np.ndarray):
        self.times_s = np.asarray(times_s, dtype=float)
        self.values = np.asarray(masts, dtype=float)
        self.rates = np.gradient(self.values, self.times_s, axis=0)
        self.accels = np.gradient(self.rates, self.times_s, axis=0)

    def _at(self, table: np.ndarray, t: np.ndarray) -> np.ndarray:
        return np.column_stack([np.interp(t, self.times_s, table[:, c]) for c in range(6)])

    def __call__(self, t_s: np.ndarray) -> MastMotion:
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        v, r, a = self._at(self.values, t), self._at(self.rates, t), self._at(self.accels, t)
        return MastMotion(v[:, :3], r[:, :3], a[:, :3], v[:, 3:], r[:, 3:], a[:, 3:])


def masts_for_obstacles(
    reference, robot: RobotParams, obstacles, dt_s: float = 0.01, replan_s: float = 0.5
) -> tuple[SampledMasts, float, float]:
    """Let :class:`~ucpr_gym.masts.planner.MastPlanner` choose the mast set-points along
    ``reference`` (decisions every ``replan_s``, the simulator's set-point law in between).

    Returns the mast motion, the smallest cable-obstacle clearance along it (m) and when.
    """
    dt_s = check_positive("dt", dt_s)
    t = reference.times(dt_s)
    p, _, a, _ = reference.sample(t)
    planner = MastPlanner(robot, obstacles, p, a, dt_s)
    masts = plan_rollout(planner, max(int(round(replan_s / dt_s)), 1))
    clearance, _ = rollout_margins(robot, obstacles, p, a, masts)
    k = int(np.argmin(clearance))
    return SampledMasts(t, masts), float(clearance[k]), float(t[k])

"""Piecewise line/arc paths with segment times (the paper's given trajectory, eq. 20-22).

A path is data: a start point and a sequence of segments, each a straight line or a circular
arc traversed at constant speed in its ``duration_s``. Sampled directly it is the *unplanned*
trajectory (velocity jumps at the vertices). YAML format (see ``configs/paths/paper.yaml``)::

    name: paper
    start_m: [0.0, 0.0, 0.3]
    segments:
      - {type: line, to_m: [0.1, 0.0, 0.3], duration_s: 10.0}
      - {type: arc, to_m: [0.0, -0.1, 0.2], center_m: [0.0, 0.0, 0.2], axis: [0, 0, -1],
         duration_s: 20.0}

An arc turns about ``axis`` (right-hand rule) through the angle in (0, 2π] that takes the start
point to ``to_m``; start and end must be equidistant from ``center_m`` and perpendicular to the
axis.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ucpr_gym.checks import check_positive, check_times
from ucpr_gym.config_io import ConfigError, config_path, load_yaml

__all__ = [
    "ArcSegment",
    "LineSegment",
    "PiecewisePath",
    "load_path",
    "load_path_arg",
    "path_from_dict",
    "paper_path",
]

_GEOM_TOL = 1e-6  # relative tolerance on arc geometry


@dataclass(frozen=True)
class LineSegment:
    """Straight line from ``start_m`` to ``end_m`` at constant velocity."""

    start_m: tuple[float, float, float]
    end_m: tuple[float, float, float]
    duration_s: float

    def evaluate(self, tau_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """p, v, a, j at times ``tau_s`` (N,) since the segment start; each (N, 3)."""
        s, e = np.asarray(self.start_m), np.asarray(self.end_m)
        vel = (e - s) / self.duration_s
        tau = np.asarray(tau_s, dtype=float)[:, None]
        zeros = np.zeros((tau.shape[0], 3))
        return s + tau * vel, zeros + vel, zeros, zeros.copy()


@dataclass(frozen=True)
class ArcSegment:
    """Circular arc about ``center_m`` turning about ``axis`` at constant angular rate."""

    start_m: tuple[float, float, float]
    end_m: tuple[float, float, float]
    center_m: tuple[float, float, float]
    axis: tuple[float, float, float]
    duration_s: float

    def frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float]:
        """Centre, in-plane unit vectors e1 (towards the start) and e2, radius and swept angle."""
        c = np.asarray(self.center_m)
        k = np.asarray(self.axis) / np.linalg.norm(self.axis)
        d0 = np.asarray(self.start_m) - c
        rho = float(np.linalg.norm(d0))
        e1 = d0 / rho
        e2 = np.cross(k, e1)
        d1 = np.asarray(self.end_m) - c
        angle = float(np.arctan2(d1 @ e2, d1 @ e1)) % (2 * np.pi)
        if angle <= _GEOM_TOL:
            angle = 2 * np.pi  # a full circle
        return c, e1, e2, rho, angle

    @property
    def angle_rad(self) -> float:
        """Angle swept, in (0, 2π]."""
        return self.frame()[4]

    @property
    def radius_m(self) -> float:
        return self.frame()[3]

    def axis_turn_times_s(self, axis: int) -> np.ndarray:
        """Times strictly inside the arc where its velocity along ``axis`` changes sign.

        Along the arc ``v_axis ∝ −sin φ e1[axis] + cos φ e2[axis]``, which vanishes at
        ``φ = atan2(e2[axis], e1[axis]) + kπ``; those inside (0, angle) are the axis extrema.
        """
        _, e1, e2, _, angle = self.frame()
        if np.hypot(e1[axis], e2[axis]) < 1e-12:  # the axis is along the arc's axis: no motion
            return np.empty(0)
        phi0 = float(np.arctan2(e2[axis], e1[axis])) % np.pi
        phis = phi0 + np.pi * np.arange(3)
        tol = 1e-9 * angle
        inside = phis[(phis > tol) & (phis < angle - tol)]
        return inside / angle * self.duration_s

    def evaluate(self, tau_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """p, v, a, j at times ``tau_s`` (N,) since the segment start; each (N, 3)."""
        c, e1, e2, rho, angle = self.frame()
        w = angle / self.duration_s
        phi = w * np.asarray(tau_s, dtype=float)[:, None]
        cos, sin = np.cos(phi), np.sin(phi)
        p = c + rho * (cos * e1 + sin * e2)
        v = rho * w * (-sin * e1 + cos * e2)
        a = -rho * w**2 * (cos * e1 + sin * e2)
        j = rho * w**3 * (sin * e1 - cos * e2)
        return p, v, a, j


Segment = LineSegment | ArcSegment


@dataclass(frozen=True)
class PiecewisePath:
    """A sequence of segments joined end to end, starting at t = 0."""

    name: str
    segments: tuple[Segment, ...]

    @property
    def start_m(self) -> np.ndarray:
        return np.asarray(self.segments[0].start_m)

    @property
    def vertex_times_s(self) -> np.ndarray:
        """Times of the vertices P0, P1, ..., Pn (n = number of segments)."""
        return np.concatenate([[0.0], np.cumsum([s.duration_s for s in self.segments])])

    @property
    def vertices_m(self) -> np.ndarray:
        """Vertex positions, shape (n + 1, 3)."""
        return np.array([self.segments[0].start_m] + [s.end_m for s in self.segments])

    @property
    def duration_s(self) -> float:
        return float(self.vertex_times_s[-1])

    @property
    def closed(self) -> bool:
        v = self.vertices_m
        return bool(np.linalg.norm(v[-1] - v[0]) <= _GEOM_TOL * max(1.0, np.abs(v).max()))

    def sample(self, t_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The given (unplanned) trajectory: p, v, a, j at times ``t_s`` (N,), each (N, 3).

        At a vertex the segment that starts there is used (the one that ends there for the
        final time), so velocities jump at vertices as in the paper's eq. 20-22.
        """
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        check_times(t, self.duration_s)
        times = self.vertex_times_s
        seg = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(self.segments) - 1)
        out = [np.empty((t.size, 3)) for _ in range(4)]
        for k, segment in enumerate(self.segments):
            m = seg == k
            if np.any(m):
                for o, val in zip(out, segment.evaluate(t[m] - times[k]), strict=True):
                    o[m] = val
        return tuple(out)  # type: ignore[return-value]

    def vertex_velocities(self) -> tuple[np.ndarray, np.ndarray]:
        """One-sided velocities at each vertex: (arriving, leaving), each (n + 1, 3).

        The path starts and ends at rest, so P0 arrives and Pn leaves with zero velocity.
        """
        n = len(self.segments)
        arrive, leave = np.zeros((n + 1, 3)), np.zeros((n + 1, 3))
        for k, s in enumerate(self.segments):
            _, v, _, _ = s.evaluate(np.array([0.0, s.duration_s]))
            leave[k], arrive[k + 1] = v[0], v[1]
        return arrive, leave

    def knot_times_s(self, axis: int) -> np.ndarray:
        """Planning knots for ``axis`` (0 = x, 1 = y, 2 = z), sorted.

        A vertex is a knot unless the axis passes through it with a continuous non-zero
        velocity (docs/physics.md §2; why X is not split at P3 of the paper loop). The start
        and end are always knots: the robot starts and ends at rest. Inside an arc, every time
        where the axis velocity changes sign (an extreme of that coordinate) is a knot too, so
        per-axis rest-to-rest planning keeps every extreme of the given path (a half circle
        whose end points share y still bulges in y).
        """
        if axis not in (0, 1, 2):
            raise ValueError(f"axis must be 0, 1 or 2, got {axis!r}")
        arrive, leave = self.vertex_velocities()
        va, vl = arrive[:, axis], leave[:, axis]
        scale = max(float(np.abs(np.concatenate([arrive, leave])).max()), 1e-300)
        tol = 1e-9 * scale
        through = (np.abs(va) > tol) & (np.abs(vl) > tol) & (np.abs(va - vl) <= tol)
        through[[0, -1]] = False
        times = self.vertex_times_s
        turns = [
            times[k] + seg.axis_turn_times_s(axis)
            for k, seg in enumerate(self.segments)
            if isinstance(seg, ArcSegment)
        ]
        return np.sort(np.concatenate([times[~through], *turns]))

    def scaled(self, speed: float) -> PiecewisePath:
        """The same path run ``speed`` times faster (every duration divided by speed)."""
        speed = check_positive("speed", speed)
        segs = tuple(
            type(s)(**{**s.__dict__, "duration_s": s.duration_s / speed}) for s in self.segments
        )
        return PiecewisePath(self.name, segs)


# --- loading ---------------------------------------------------------------------------------


def _vec3(value: Any, where: str) -> tuple[float, float, float]:
    ok = (
        isinstance(value, (list, tuple))
        and len(value) == 3
        and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v)
            for v in value
        )
    )
    if not ok:
        raise ConfigError(f"{where}: expected a list of 3 finite numbers, got {value!r}")
    return tuple(float(v) for v in value)  # type: ignore[return-value]


_SEG_KEYS = {
    "line": {"type", "to_m", "duration_s"},
    "arc": {"type", "to_m", "center_m", "axis", "duration_s"},
}


def _segment(raw: Any, start: tuple[float, float, float], where: str) -> Segment:
    if not isinstance(raw, dict):
        raise ConfigError(f"{where}: expected a mapping, got {raw!r}")
    kind = raw.get("type")
    if kind not in _SEG_KEYS:
        raise ConfigError(f"{where}.type: expected 'line' or 'arc', got {kind!r}")
    keys = _SEG_KEYS[kind]
    if set(raw) - keys:
        raise ConfigError(
            f"{where}: unknown key(s) {sorted(set(raw) - keys)}; allowed for {kind}: {sorted(keys)}"
        )
    if keys - set(raw):
        raise ConfigError(f"{where}: missing key(s) {sorted(keys - set(raw))}")
    dur = raw["duration_s"]
    if (
        isinstance(dur, bool)
        or not isinstance(dur, (int, float))
        or not np.isfinite(dur)
        or dur <= 0
    ):
        raise ConfigError(f"{where}.duration_s: must be a finite number > 0, got {dur!r}")
    end = _vec3(raw["to_m"], f"{where}.to_m")
    if kind == "line":  # to_m == start is a dwell (the end-effector holds still)
        return LineSegment(start, end, float(dur))
    center = _vec3(raw["center_m"], f"{where}.center_m")
    axis = _vec3(raw["axis"], f"{where}.axis")
    k = np.asarray(axis)
    if np.linalg.norm(k) < 1e-12:
        raise ConfigError(f"{where}.axis: must be non-zero, got {axis!r}")
    k = k / np.linalg.norm(k)
    d0, d1 = np.asarray(start) - center, np.asarray(end) - center
    r0, r1 = np.linalg.norm(d0), np.linalg.norm(d1)
    if r0 < 1e-9:
        raise ConfigError(f"{where}.center_m: {center!r} coincides with the arc start {start!r}")
    if abs(r1 - r0) > _GEOM_TOL * r0:
        raise ConfigError(
            f"{where}.to_m: {end!r} is {r1:.6g} m from center_m but the start is "
            f"{r0:.6g} m from it (an arc needs equal radii)"
        )
    for name, d in (("start", d0), ("to_m", d1)):
        if abs(d @ k) > _GEOM_TOL * r0:
            raise ConfigError(
                f"{where}.axis: {axis!r} is not perpendicular to the {name} radius of the arc"
            )
    return ArcSegment(start, end, center, tuple(float(v) for v in k), float(dur))


def path_from_dict(data: Any, source: str = "<dict>") -> PiecewisePath:
    """Build a PiecewisePath from the YAML structure described in the module docstring."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected a mapping with keys name, start_m, segments")
    allowed = {"name", "start_m", "segments"}
    if set(data) - allowed:
        raise ConfigError(
            f"{source}: unknown key(s) {sorted(set(data) - allowed)}; allowed: {sorted(allowed)}"
        )
    if {"start_m", "segments"} - set(data):
        raise ConfigError(f"{source}: missing key(s) {sorted({'start_m', 'segments'} - set(data))}")
    name = data.get("name", Path(source).stem)
    if not isinstance(name, str):
        raise ConfigError(f"{source}: name: expected a string, got {name!r}")
    raw_segments = data["segments"]
    if not isinstance(raw_segments, list) or not raw_segments:
        raise ConfigError(f"{source}: segments: expected a non-empty list, got {raw_segments!r}")
    start = _vec3(data["start_m"], f"{source}: start_m")
    segments = []
    for k, raw in enumerate(raw_segments):
        seg = _segment(raw, start, f"{source}: segments[{k}]")
        segments.append(seg)
        start = seg.end_m
    return PiecewisePath(name, tuple(segments))


def load_path(path: str | Path) -> PiecewisePath:
    """Load a path YAML file."""
    return path_from_dict(load_yaml(path), str(path))


def paper_path() -> PiecewisePath:
    """The paper's six-segment closed loop (configs/paths/paper.yaml)."""
    return load_path(config_path("paths/paper.yaml"))


def load_path_arg(path: str | Path) -> PiecewisePath:
    """The paper's loop (``"paper"``) or a path YAML file: an env's or a scenario bank's
    ``path`` argument."""
    if path == "paper":
        return paper_path()
    if not isinstance(path, (str, Path)):
        raise ValueError(f"path must be 'paper', 'random' or a YAML file, got {path!r}")
    return load_path(path)

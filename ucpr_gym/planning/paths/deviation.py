"""How far a planned reference strays from its given path (distance to the curve, not in time).

Per-axis planning between knots keeps the knots but not the curve between them: over an arc the
three axes move with independent time laws, so the planned point leaves the circle. This module
measures that distance on a dense grid and turns a too-large one into an error that names the
segment, the time and the size.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ucpr_gym.checks import check_positive
from ucpr_gym.planning.paths.reference import Reference
from ucpr_gym.planning.paths.segments import ArcSegment, LineSegment, PiecewisePath
from ucpr_gym.planning.timing.feasibility import MAX_CHECK_SAMPLES

__all__ = [
    "DeviationError",
    "arc_distance_m",
    "path_deviation_m",
    "PathDeviation",
    "check_deviation",
    "distance_to_path_m",
    "line_distance_m",
    "max_deviation",
]


def line_distance_m(line: LineSegment, points_m: np.ndarray) -> np.ndarray:
    """Euclidean distance from points (N, 3) to the line segment (a dwell is one point)."""
    s, e = np.asarray(line.start_m), np.asarray(line.end_m)
    pts = np.asarray(points_m, dtype=float)
    d = e - s
    dd = float(d @ d)
    lam = np.zeros(len(pts)) if dd == 0.0 else np.clip((pts - s) @ d / dd, 0.0, 1.0)
    return np.linalg.norm(pts - (s + lam[:, None] * d), axis=1)


def distance_to_path_m(path: PiecewisePath, points_m: np.ndarray) -> np.ndarray:
    """Distance from points (N, 3) to the nearest point of any segment of ``path``, (N,)."""
    pts = np.atleast_2d(np.asarray(points_m, dtype=float))
    dist = [
        arc_distance_m(seg, pts) if isinstance(seg, ArcSegment) else line_distance_m(seg, pts)
        for seg in path.segments
    ]
    return np.min(dist, axis=0)


@dataclass(frozen=True)
class PathDeviation:
    """The largest distance of the planned path from the given one.

    Attributes:
        max_m: the distance (m).
        time_s: when it occurs, on the reference's clock.
        segment: 1-based index of the given segment being run at that time.
        n_samples: size of the grid it was searched on.
    """

    max_m: float
    time_s: float
    segment: int
    n_samples: int


def max_deviation(reference: Reference, rate_hz: float = 1000.0, min_samples: int = 20001):
    """Largest distance of ``reference`` to its given path, on a grid independent of any output
    sample period: ``max(rate_hz · duration, min_samples)`` points (the geometry does not depend
    on ``speed``, so a slow loop is not searched more finely than a fast one).
    """
    check_positive("rate_hz", rate_hz)
    n = max(int(np.ceil(min(reference.duration_s * rate_hz, 1e15))) + 1, int(min_samples))
    n = min(n, MAX_CHECK_SAMPLES)  # bounded memory for very slow plans
    t = np.linspace(0.0, reference.duration_s, n)
    t = np.union1d(t, reference.scaled_path.vertex_times_s)
    dist = distance_to_path_m(reference.path, reference.sample(t)[0])
    k = int(np.argmax(dist))
    times = reference.scaled_path.vertex_times_s
    seg = int(np.clip(np.searchsorted(times, t[k], side="right") - 1, 0, len(times) - 2))
    return PathDeviation(float(dist[k]), float(t[k]), seg + 1, int(t.size))


class DeviationError(ValueError):
    """The planned path strays further from the given path than allowed.

    Attributes:
        deviation: the :class:`PathDeviation` found.
        limit_m: the allowed distance.
    """

    def __init__(self, deviation: PathDeviation, limit_m: float, method: str):
        self.deviation, self.limit_m = deviation, limit_m
        d = deviation
        super().__init__(
            f"the {method} plan deviates {1e3 * d.max_m:.3f} mm from the given path at "
            f"t={d.time_s:.3f} s (segment {d.segment}), more than the allowed "
            f"{1e3 * limit_m:g} mm (--max-deviation-m {limit_m:g})"
        )


def check_deviation(reference: Reference, limit_m: float) -> PathDeviation:
    """The deviation of ``reference``; raises :class:`DeviationError` above ``limit_m``."""
    limit_m = check_positive("max deviation (m)", limit_m)
    dev = max_deviation(reference)
    if dev.max_m > limit_m:
        raise DeviationError(dev, limit_m, reference.method)
    return dev


def arc_distance_m(arc: ArcSegment, points_m: np.ndarray) -> np.ndarray:
    """Euclidean distance from points (N, 3) to the arc (the curve itself, not its circle)."""
    c, e1, e2, rho, angle = arc.frame()
    d = np.asarray(points_m, dtype=float) - c
    phi = np.arctan2(d @ e2, d @ e1) % (2 * np.pi)
    # Outside the swept range: clamp to the nearer end.
    outside = phi > angle
    nearer_end = np.where(phi - angle < 2 * np.pi - phi, angle, 0.0)
    phi = np.where(outside, nearer_end, phi)
    nearest = c + rho * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)
    return np.linalg.norm(points_m - nearest, axis=1)


def path_deviation_m(
    reference: Reference, seg_indices: tuple[int, ...], n: int = 20001
) -> tuple[float, float]:
    """Max deviation of the planned path from the given arcs ``seg_indices`` over their time.

    Returns (geometric, time-matched): the largest distance of a planned point to the nearest
    point of the given arcs, and the largest |p_planned(t) − p_given(t)|.
    """
    path = reference.scaled_path
    times = path.vertex_times_s
    t0, t1 = times[min(seg_indices)], times[max(seg_indices) + 1]
    t = np.linspace(t0, t1, n)
    planned = reference.sample(t)[0]
    given = path.sample(t)[0]
    arcs = [path.segments[k] for k in seg_indices]
    if not all(isinstance(a, ArcSegment) for a in arcs):
        raise ValueError(f"segments {seg_indices} are not all arcs")
    geo = np.min([arc_distance_m(a, planned) for a in arcs], axis=0)
    return float(geo.max()), float(np.linalg.norm(planned - given, axis=1).max())

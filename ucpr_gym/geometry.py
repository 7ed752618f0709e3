"""Obstacles and segment-to-obstacle distances (pure numpy, vectorised).

Obstacles are convex: :class:`Sphere`, :class:`Box` (rotated about Z by ``yaw_rad``) and
:class:`Cylinder` (vertical axis). The distance from a point to an obstacle is analytic (zero
inside). Along a segment ``a + t (b − a)``, t ∈ [0, 1], that distance is a convex function of t
(distance to a convex set), so its minimum is closed-form for spheres and, for boxes and
cylinders, lies in the bracket around the best of a set of samples: a vectorised grid refinement
narrows t to ~1e-7 of the segment (sub-micrometre for a metre of cable; the result is never
below the true distance by more than that). A cable touches or crosses an obstacle where the
distance is 0.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "Box",
    "Cylinder",
    "SEGMENT_GRIDS",
    "Obstacle",
    "Sphere",
    "grouped_point_distances",
    "obstacle_arrays",
    "paired_segment_distances",
    "point_distance",
    "segment_distance",
    "segment_distances",
]

# Grid refinement: 257 samples, then four rounds of 33 inside the best bracket; the bracket
# shrinks to (2/256)·(1/16)^4 ≈ 1.2e-7 of the segment (a sub-micrometre distance error).
_GRID = (257, 33, 33, 33, 33)
_GRIDS = tuple(np.linspace(0.0, 1.0, n) for n in _GRID)
#: The refinement's sample points per round (for a compiled copy of the refinement).
SEGMENT_GRIDS = _GRIDS


def _vec3(value: Sequence[float], name: str) -> tuple[float, float, float]:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be 3 finite numbers, got {value!r}")
    return (float(arr[0]), float(arr[1]), float(arr[2]))


def _positive(value: float, name: str) -> float:
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not math.isfinite(value)
        or value <= 0
    ):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class Sphere:
    """A ball of ``radius_m`` about ``center_m``."""

    center_m: tuple[float, float, float]
    radius_m: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center_m", _vec3(self.center_m, "Sphere.center_m"))
        object.__setattr__(self, "radius_m", _positive(self.radius_m, "Sphere.radius_m"))


@dataclass(frozen=True)
class Box:
    """A box of ``half_extents_m`` about ``center_m``, turned by ``yaw_rad`` about Z."""

    center_m: tuple[float, float, float]
    half_extents_m: tuple[float, float, float]
    yaw_rad: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "center_m", _vec3(self.center_m, "Box.center_m"))
        he = _vec3(self.half_extents_m, "Box.half_extents_m")
        for k, v in enumerate(he):
            _positive(v, f"Box.half_extents_m[{k}]")
        object.__setattr__(self, "half_extents_m", he)
        if not math.isfinite(self.yaw_rad):
            raise ValueError(f"Box.yaw_rad must be finite, got {self.yaw_rad!r}")
        object.__setattr__(self, "yaw_rad", float(self.yaw_rad))


@dataclass(frozen=True)
class Cylinder:
    """A vertical cylinder of ``radius_m`` and ``height_m`` centred on ``center_m``."""

    center_m: tuple[float, float, float]
    radius_m: float
    height_m: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center_m", _vec3(self.center_m, "Cylinder.center_m"))
        object.__setattr__(self, "radius_m", _positive(self.radius_m, "Cylinder.radius_m"))
        object.__setattr__(self, "height_m", _positive(self.height_m, "Cylinder.height_m"))


Obstacle = Sphere | Box | Cylinder


def obstacle_arrays(obstacles: Sequence[Obstacle]) -> tuple[type, np.ndarray, np.ndarray]:
    """Centres (O, 3) and shape parameters (O, k) of same-type obstacles."""
    kind = type(obstacles[0])
    centers = np.array([o.center_m for o in obstacles], dtype=float)
    if kind is Sphere:
        extra = np.array([[o.radius_m] for o in obstacles])
    elif kind is Box:
        extra = np.array(
            [[*o.half_extents_m, math.cos(o.yaw_rad), math.sin(o.yaw_rad)] for o in obstacles]
        )
    elif kind is Cylinder:
        extra = np.array([[o.radius_m, o.height_m / 2] for o in obstacles])
    else:
        raise TypeError(f"not an obstacle: {obstacles[0]!r}")
    return kind, centers, extra


def grouped_point_distances(
    kind: type, centers: np.ndarray, extra: np.ndarray, points: np.ndarray
) -> np.ndarray:
    """Distances of points (..., O, n, 3) to O same-type obstacles; shape (..., O, n)."""
    p = points - centers[:, None, :]
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    e = [extra[:, k, None] for k in range(extra.shape[1])]
    if kind is Sphere:
        return np.maximum(np.sqrt(x * x + y * y + z * z) - e[0], 0.0)
    if kind is Box:
        c, s = e[3], e[4]
        ox = np.maximum(np.abs(c * x + s * y) - e[0], 0.0)
        oy = np.maximum(np.abs(c * y - s * x) - e[1], 0.0)
        oz = np.maximum(np.abs(z) - e[2], 0.0)
        return np.sqrt(ox * ox + oy * oy + oz * oz)
    radial = np.maximum(np.sqrt(x * x + y * y) - e[0], 0.0)
    axial = np.maximum(np.abs(z) - e[1], 0.0)
    return np.sqrt(radial * radial + axial * axial)


def point_distance(obstacle: Obstacle, points_m: np.ndarray) -> np.ndarray:
    """Euclidean distance from points (..., 3) to the obstacle, 0 inside; shape (...)."""
    p = np.asarray(points_m, dtype=float)
    kind, centers, extra = obstacle_arrays([obstacle])
    return grouped_point_distances(kind, centers, extra, p[..., None, None, :])[..., 0, 0]


def _segment_group(
    kind: type, centers: np.ndarray, extra: np.ndarray, a: np.ndarray, d: np.ndarray
) -> np.ndarray:
    """Distances (S, O) of segments a + t d (S, 3) to O same-type obstacles: every pair of
    :func:`paired_segment_distances`."""
    s, o = a.shape[0], centers.shape[0]
    pairs = paired_segment_distances(
        kind,
        np.tile(centers, (s, 1)),
        np.tile(extra, (s, 1)),
        np.repeat(a, o, axis=0),
        np.repeat(d, o, axis=0),
    )
    return pairs.reshape(s, o)


def paired_segment_distances(
    kind: type, centers: np.ndarray, extra: np.ndarray, a: np.ndarray, d: np.ndarray
) -> np.ndarray:
    """Distance (P,) of segment ``a[j] + t d[j]`` (P, 3) to obstacle j of type ``kind``
    (centres (P, 3) and shape parameters (P, k) as :func:`obstacle_arrays` gives them): one
    obstacle per segment, so that segments of scenes with different obstacles (a batch of
    robots) are measured in one call; each pair's result is that of
    :func:`segment_distances` for it, bit for bit."""
    if kind is Sphere:
        dd = np.sum(d * d, axis=-1)
        rel = centers - a
        t = np.sum(rel * d, axis=-1) / np.where(dd > 0, dd, 1.0)
        t = np.clip(np.where(dd > 0, t, 0.0), 0.0, 1.0)
        return grouped_point_distances(kind, centers, extra, (a + t[:, None] * d)[:, None, :])[:, 0]
    # Convex in t: sample, keep the bracket around the best sample, sample it again.
    a_, d_ = a[:, None, :], d[:, None, :]
    lo, width = np.zeros(len(a)), np.ones(len(a))
    best = np.full(len(a), np.inf)
    for n, grid in zip(_GRID, _GRIDS, strict=True):
        t = lo[:, None] + width[:, None] * grid
        f = grouped_point_distances(kind, centers, extra, a_ + t[..., None] * d_)
        k = f.argmin(axis=-1)
        best = np.minimum(best, f.min(axis=-1))
        step = width / (n - 1)
        lo = np.maximum(lo + (k - 1) * step, 0.0)
        width = np.minimum(2 * step, 1.0 - lo)
    return best


def _segments(a_m: np.ndarray, b_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, tuple]:
    a, b = np.broadcast_arrays(np.asarray(a_m, dtype=float), np.asarray(b_m, dtype=float))
    if a.shape[-1:] != (3,):
        raise ValueError(f"segment end points must have shape (..., 3), got {a.shape}")
    shape = a.shape[:-1]
    a = a.reshape(-1, 3)
    return a, b.reshape(-1, 3) - a, shape


def segment_distance(obstacle: Obstacle, a_m: np.ndarray, b_m: np.ndarray) -> np.ndarray:
    """Minimum distance between segments a→b (..., 3) and the obstacle, 0 if they meet."""
    a, d, shape = _segments(a_m, b_m)
    return _segment_group(*obstacle_arrays([obstacle]), a, d)[:, 0].reshape(shape)


def segment_distances(
    a_m: np.ndarray, b_m: np.ndarray, obstacles: Sequence[Obstacle]
) -> np.ndarray:
    """Distances of segments a→b (S, 3) to each obstacle: shape (S, len(obstacles)).

    Obstacles of one type are handled together, so the cost grows with the number of types,
    not of obstacles.
    """
    a, d, _ = _segments(
        np.asarray(a_m, dtype=float).reshape(-1, 3), np.asarray(b_m, dtype=float).reshape(-1, 3)
    )
    if not all(type(o) in (Sphere, Box, Cylinder) for o in obstacles):
        raise TypeError(f"not obstacles: {obstacles!r}")
    out = np.zeros((a.shape[0], len(obstacles)))
    for kind in (Sphere, Box, Cylinder):
        idx = [k for k, o in enumerate(obstacles) if type(o) is kind]
        if idx:
            out[:, idx] = _segment_group(*obstacle_arrays([obstacles[k] for k in idx]), a, d)
    return out

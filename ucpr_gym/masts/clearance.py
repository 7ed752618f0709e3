"""Batched clearance of cable segments to convex obstacles, by a golden-section search.

Pure numpy (no pybullet), so that the mast planners (:mod:`ucpr_gym.masts.planner`,
:mod:`ucpr_gym.masts.route`), the scenario generator and the tests share one computation.

Clearance of a cable segment ``B + t (A − B)`` to a convex obstacle is a convex function of t,
so a golden-section search on t ∈ [0, 1] finds its minimum; :func:`segment_clearance` runs it
vectorised over any batch of segments (``_GOLDEN_ITERS`` iterations: the bracket shrinks to
0.618^32 ≈ 2e-7 of the segment, 0.1 µm on a 0.6 m cable). It costs one point-distance
evaluation per iteration for the whole batch, so a planner can score thousands of cable
poses per decision (about 15x faster than :func:`ucpr_gym.geometry.segment_distances` on a
batch of 2,000 segments; slower than it for a single pose, which is what the env uses). With
``cap_m`` and numba installed it runs compiled per segment
(:mod:`~ucpr_gym.masts.clearance_kernel`, the same results).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ucpr_gym.geometry import (
    Box,
    Cylinder,
    Obstacle,
    Sphere,
    grouped_point_distances,
    obstacle_arrays,
)
from ucpr_gym.masts import clearance_kernel

__all__ = ["capped_search", "segment_clearance", "segment_gap_bound"]

_GOLDEN_ITERS = 32
_INV_PHI = (math.sqrt(5.0) - 1.0) / 2.0
_KERNEL_KIND = {
    Sphere: clearance_kernel.SPHERE,
    Box: clearance_kernel.BOX,
    Cylinder: clearance_kernel.CYLINDER,
}


def segment_clearance(
    a_m: np.ndarray,
    b_m: np.ndarray,
    obstacles: Sequence[Obstacle],
    iterations: int = _GOLDEN_ITERS,
    cap_m: float | None = None,
) -> np.ndarray:
    """Distances of segments a→b (..., 3) to each obstacle, shape (..., n_obstacles); 0 if
    they meet (golden-section search on the convex distance along the segment; fewer
    ``iterations`` trade accuracy for speed: the bracket is 0.618^iterations of the segment,
    and the distance is never underestimated).

    With ``cap_m`` the result is ``min(distance, cap_m)``: a segment whose distance to an
    obstacle's bounding sphere is already ≥ ``cap_m`` gets ``cap_m`` without the search (a
    planner that only scores clearances below a cap skips most segments this way)."""
    a = np.asarray(a_m, dtype=float)
    b = np.asarray(b_m, dtype=float)
    shape = np.broadcast_shapes(a.shape, b.shape)[:-1]
    a = np.broadcast_to(a, (*shape, 3)).reshape(-1, 3)
    d = np.broadcast_to(b, (*shape, 3)).reshape(-1, 3) - a
    out = np.zeros((a.shape[0], len(obstacles)))
    if cap_m is not None:
        for k, o in enumerate(obstacles):
            out[:, k] = _capped_column(a, d, o, iterations, cap_m)
        return out.reshape(*shape, len(obstacles))
    for kind in (Sphere, Box, Cylinder):
        idx = [k for k, o in enumerate(obstacles) if type(o) is kind]
        if idx:
            out[:, idx] = _golden(*obstacle_arrays([obstacles[k] for k in idx]), a, d, iterations)
    return out.reshape(*shape, len(obstacles))


def _bounds(o: Obstacle) -> tuple[np.ndarray, float, float]:
    """Centre, horizontal radius and vertical half-extent of a vertical cylinder holding
    ``o`` (a sphere: its centre and radius, inf half-extent marks it)."""
    c = np.asarray(o.center_m, dtype=float)
    if isinstance(o, Box):
        return c, float(math.hypot(o.half_extents_m[0], o.half_extents_m[1])), o.half_extents_m[2]
    if isinstance(o, Cylinder):
        return c, float(o.radius_m), o.height_m / 2
    return c, float(o.radius_m), math.inf


def _capped_column(
    a: np.ndarray, d: np.ndarray, o: Obstacle, iterations: int, cap_m: float
) -> np.ndarray:
    """``min(distance, cap_m)`` (S,) of segments a + t d to ``o``: the bound, then the search
    of the near segments; compiled (the same operations, the same results) if numba is
    installed."""
    if clearance_kernel.AVAILABLE:
        kind, centers, extra = obstacle_arrays([o])
        _, radius, half_z = _bounds(o)
        return clearance_kernel.capped_clearance(
            _KERNEL_KIND[kind], centers[0], extra[0], radius, half_z, a, d, iterations, cap_m
        )
    out = np.full(len(a), float(cap_m))
    near = segment_gap_bound(a, d, o) < cap_m
    if np.any(near):
        out[near] = capped_search(a[near], d[near], o, iterations, cap_m)
    return out


def capped_search(
    a: np.ndarray, d: np.ndarray, o: Obstacle, iterations: int, cap_m: float
) -> np.ndarray:
    """``min(distance, cap_m)`` (S,) of segments a + t d (S, 3) to ``o`` by the golden-section
    search (each segment's result does not depend on the others in the batch)."""
    return np.minimum(_golden(*obstacle_arrays([o]), a, d, iterations)[:, 0], cap_m)


def segment_gap_bound(a: np.ndarray, d: np.ndarray, o: Obstacle) -> np.ndarray:
    """Lower bound (S,) of the distance of segments a + t d to ``o``: for a sphere the
    distance to it; else the larger of the horizontal gap (the segment's projection to
    the bounding disc) and the vertical gap (its z range to the obstacle's); a projection
    never lengthens a distance."""
    c, r, hz = _bounds(o)
    dims = slice(0, 3) if math.isinf(hz) else slice(0, 2)
    rel, dv = c[dims] - a[:, dims], d[:, dims]
    dd = np.einsum("ij,ij->i", dv, dv)
    t = np.clip(np.einsum("ij,ij->i", rel, dv) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    gap = rel - t[:, None] * dv
    out = np.sqrt(np.einsum("ij,ij->i", gap, gap)) - r
    if math.isinf(hz):
        return out
    z0, z1 = a[:, 2], a[:, 2] + d[:, 2]
    lo, hi = np.minimum(z0, z1), np.maximum(z0, z1)
    return np.maximum(out, np.maximum(lo - (c[2] + hz), (c[2] - hz) - hi))


def _golden(
    kind: type,
    centers: np.ndarray,
    extra: np.ndarray,
    a: np.ndarray,
    d: np.ndarray,
    iterations: int,
) -> np.ndarray:
    a_, d_ = a[:, None, None, :], d[:, None, None, :]

    def f(t: np.ndarray) -> np.ndarray:  # t (S, O) -> distances (S, O)
        return grouped_point_distances(kind, centers, extra, a_ + t[..., None, None] * d_)[..., 0]

    shape = (a.shape[0], centers.shape[0])
    lo, hi = np.zeros(shape), np.ones(shape)
    c, e = hi - _INV_PHI, lo + _INV_PHI  # interior points c < e
    fc, fe = f(c), f(e)
    best = np.minimum(np.minimum(f(lo), f(hi)), np.minimum(fc, fe))
    for _ in range(iterations):
        left = fc < fe  # the minimum lies in [lo, e]; else in [c, hi]
        hi, lo = np.where(left, e, hi), np.where(left, lo, c)
        x = np.where(left, hi - _INV_PHI * (hi - lo), lo + _INV_PHI * (hi - lo))
        fx = f(x)
        best = np.minimum(best, fx)
        c, fc, e, fe = (
            np.where(left, x, e),
            np.where(left, fx, fe),
            np.where(left, c, x),
            np.where(left, fc, fx),
        )
    return best

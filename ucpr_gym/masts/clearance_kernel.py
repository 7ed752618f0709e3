"""A compiled capped segment clearance (optional numba): the bound, then the golden section.

:func:`~ucpr_gym.masts.clearance.segment_clearance` with a cap bounds every segment
(:func:`~ucpr_gym.masts.clearance.segment_gap_bound`) and searches the near ones
(:func:`~ucpr_gym.masts.clearance.capped_search`), in numpy over the whole batch. This
module does the same per segment in one compiled loop (no temporaries), with the very same
floating-point operations in the same order, so its results equal numpy's bit for bit (a test
compares them on random segments of every obstacle kind; numba does not contract a*b + c into
a fused multiply-add unless ``fastmath`` is on). The scenario bank's generator spends most of
its time here. Without numba (``pip install numba``, the ``fast`` extra) :data:`AVAILABLE` is
False and the numpy code runs.
"""

from __future__ import annotations

import math

import numpy as np

try:
    import numba
except ImportError:  # pragma: no cover - exercised where numba is absent
    numba = None

__all__ = ["AVAILABLE", "capped_clearance", "paired_grid_distances"]

AVAILABLE = numba is not None
_INV_PHI = (math.sqrt(5.0) - 1.0) / 2.0
SPHERE, BOX, CYLINDER = 0, 1, 2


def _distance(kind, cx, cy, cz, e, ax, ay, az, dx, dy, dz, t):  # noqa: ANN001, ANN202
    """Distance of the point a + t d to the obstacle (``grouped_point_distances``' law)."""
    x = (ax + t * dx) - cx
    y = (ay + t * dy) - cy
    z = (az + t * dz) - cz
    if kind == SPHERE:
        return max(math.sqrt(x * x + y * y + z * z) - e[0], 0.0)
    if kind == BOX:
        ox = max(abs(e[3] * x + e[4] * y) - e[0], 0.0)
        oy = max(abs(e[3] * y - e[4] * x) - e[1], 0.0)
        oz = max(abs(z) - e[2], 0.0)
        return math.sqrt(ox * ox + oy * oy + oz * oz)
    radial = max(math.sqrt(x * x + y * y) - e[0], 0.0)
    axial = max(abs(z) - e[1], 0.0)
    return math.sqrt(radial * radial + axial * axial)


def _capped(kind, center, e, radius, half_z, a, d, iterations, cap, out):  # noqa: ANN001, ANN202
    cx, cy, cz = center[0], center[1], center[2]
    sphere = kind == SPHERE
    for s in range(a.shape[0]):
        ax, ay, az = a[s, 0], a[s, 1], a[s, 2]
        dx, dy, dz = d[s, 0], d[s, 1], d[s, 2]
        # the bound of segment_gap_bound
        rx, ry = cx - ax, cy - ay
        if sphere:
            rz = cz - az
            dd = dx * dx + dy * dy + dz * dz
            rd = rx * dx + ry * dy + rz * dz
        else:
            dd = dx * dx + dy * dy
            rd = rx * dx + ry * dy
        t = min(max(rd / (dd if dd > 0 else 1.0), 0.0), 1.0)
        gx, gy = rx - t * dx, ry - t * dy
        if sphere:
            gz = rz - t * dz
            bound = math.sqrt(gx * gx + gy * gy + gz * gz) - radius
        else:
            bound = math.sqrt(gx * gx + gy * gy) - radius
            z0, z1 = az, az + dz
            lo_z, hi_z = min(z0, z1), max(z0, z1)
            bound = max(bound, max(lo_z - (cz + half_z), (cz - half_z) - hi_z))
        if not bound < cap:
            out[s] = cap
            continue
        # the golden section of mast_planner._golden
        lo, hi = 0.0, 1.0
        c, ee = hi - _INV_PHI, lo + _INV_PHI
        fc = _distance(kind, cx, cy, cz, e, ax, ay, az, dx, dy, dz, c)
        fe = _distance(kind, cx, cy, cz, e, ax, ay, az, dx, dy, dz, ee)
        f0 = _distance(kind, cx, cy, cz, e, ax, ay, az, dx, dy, dz, lo)
        f1 = _distance(kind, cx, cy, cz, e, ax, ay, az, dx, dy, dz, hi)
        best = min(min(f0, f1), min(fc, fe))
        for _ in range(iterations):
            if fc < fe:
                hi = ee
                x = hi - _INV_PHI * (hi - lo)
                fx = _distance(kind, cx, cy, cz, e, ax, ay, az, dx, dy, dz, x)
                ee, fe = c, fc
                c, fc = x, fx
            else:
                lo = c
                x = lo + _INV_PHI * (hi - lo)
                fx = _distance(kind, cx, cy, cz, e, ax, ay, az, dx, dy, dz, x)
                c, fc = ee, fe
                ee, fe = x, fx
            best = min(best, fx)
        out[s] = min(best, cap)


def _paired_grid(kind, centers, extras, a, d, grids, sizes, out):  # noqa: ANN001, ANN202
    """The grid refinement of ``geometry.paired_segment_distances``, one pair at a time."""
    for p in range(a.shape[0]):
        cx, cy, cz = centers[p, 0], centers[p, 1], centers[p, 2]
        e = extras[p]
        ax, ay, az = a[p, 0], a[p, 1], a[p, 2]
        dx, dy, dz = d[p, 0], d[p, 1], d[p, 2]
        lo, width, best = 0.0, 1.0, math.inf
        for r in range(sizes.shape[0]):
            n = sizes[r]
            k, f_min = 0, math.inf
            for i in range(n):
                f = _distance(kind, cx, cy, cz, e, ax, ay, az, dx, dy, dz, lo + width * grids[r, i])
                if f < f_min:
                    k, f_min = i, f
            best = min(best, f_min)
            step = width / (n - 1)
            lo = max(lo + (k - 1) * step, 0.0)
            width = min(2 * step, 1.0 - lo)
        out[p] = best


if AVAILABLE:
    _distance = numba.njit(cache=True, nogil=True, inline="always")(_distance)
    _capped = numba.njit(cache=True, nogil=True)(_capped)
    _paired_grid = numba.njit(cache=True, nogil=True)(_paired_grid)


def capped_clearance(
    kind: int,
    center: np.ndarray,
    extra: np.ndarray,
    radius_m: float,
    half_height_m: float,
    a: np.ndarray,
    d: np.ndarray,
    iterations: int,
    cap_m: float,
) -> np.ndarray:
    """``min(cap_m, distance)`` (S,) of segments a + t d (S, 3) to one obstacle (``kind``
    SPHERE/BOX/CYLINDER, ``center`` (3,), ``extra`` its shape row of ``obstacle_arrays``,
    ``radius_m``/``half_height_m`` its bounding cylinder); compiled if :data:`AVAILABLE`."""
    out = np.empty(len(a))
    _capped(
        kind,
        np.ascontiguousarray(center, dtype=float),
        np.ascontiguousarray(extra, dtype=float),
        float(radius_m),
        float(half_height_m),
        np.ascontiguousarray(a, dtype=float),
        np.ascontiguousarray(d, dtype=float),
        int(iterations),
        float(cap_m),
        out,
    )
    return out


def paired_grid_distances(
    kind: int,
    centers: np.ndarray,
    extras: np.ndarray,
    a: np.ndarray,
    d: np.ndarray,
    grids: tuple[np.ndarray, ...],
) -> np.ndarray:
    """Distance (P,) of segment a[j] + t d[j] (P, 3) to obstacle j (``kind`` BOX or
    CYLINDER, centres (P, 3), shape rows (P, k) of ``obstacle_arrays``) by the grid
    refinement of :func:`ucpr_gym.geometry.paired_segment_distances` over ``grids`` (its
    sample points per round); compiled if :data:`AVAILABLE`."""
    sizes = np.array([len(g) for g in grids], dtype=np.int64)
    table = np.zeros((len(grids), int(sizes.max())))
    for r, g in enumerate(grids):
        table[r, : len(g)] = g
    out = np.empty(len(a))
    _paired_grid(
        int(kind),
        np.ascontiguousarray(centers, dtype=float),
        np.ascontiguousarray(extras, dtype=float),
        np.ascontiguousarray(a, dtype=float),
        np.ascontiguousarray(d, dtype=float),
        table,
        sizes,
        out,
    )
    return out

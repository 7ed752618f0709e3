"""Figures of a plan that the paper discusses: per-segment peaks and deviation from the path."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ucpr_gym.planning.paths import ArcSegment
from ucpr_gym.planning.reference import Reference

__all__ = ["SegmentPeaks", "arc_distance_m", "path_deviation_m", "segment_peaks"]


@dataclass(frozen=True)
class SegmentPeaks:
    """Peak |velocity| and |acceleration| of one planned axis segment, with their times."""

    axis: str
    t0_s: float
    t1_s: float
    delta_m: float
    v_peak_m_s: float
    t_v_peak_s: float
    a_peak_m_s2: float
    t_a_peak_s: float


def segment_peaks(reference: Reference, n: int = 20001) -> list[SegmentPeaks]:
    """Peaks of every moving planned segment (|Δp| > 0) per axis, on ``n`` samples each."""
    out = []
    for axis in range(3):
        for seg in reference.axis_segments(axis):
            prof = seg.profile
            if abs(prof.p1 - prof.p0) < 1e-12:
                continue
            tau = np.linspace(0.0, prof.duration_s, n)
            _, v, a, _ = prof(tau)
            iv, ia = int(np.argmax(np.abs(v))), int(np.argmax(np.abs(a)))
            out.append(
                SegmentPeaks(
                    "xyz"[axis],
                    seg.t0_s,
                    seg.t1_s,
                    prof.p1 - prof.p0,
                    float(abs(v[iv])),
                    seg.t0_s + tau[iv],
                    float(abs(a[ia])),
                    seg.t0_s + tau[ia],
                )
            )
    return out


def arc_distance_m(arc: ArcSegment, points_m: np.ndarray) -> np.ndarray:
    """Euclidean distance from points (N, 3) to the arc (the curve itself, not its circle)."""
    c, e1, e2, rho, angle = arc._frame()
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

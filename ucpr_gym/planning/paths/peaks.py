"""Numbers of a plan that the paper discusses: per-axis segment peaks of |v| and |a| with their
times (the deviation from the given path is in :mod:`ucpr_gym.planning.paths.deviation`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ucpr_gym.planning.paths.reference import Reference

__all__ = ["SegmentPeaks", "segment_peaks"]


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

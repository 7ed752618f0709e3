"""Small argument checks shared across the package (errors name the bad value)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["check_positive", "check_times"]


def check_positive(name: str, value: object) -> float:
    """``value`` as a float if it is a finite real number > 0, else ValueError naming it."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if not ok or not math.isfinite(float(value)) or float(value) <= 0:  # type: ignore[arg-type]
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)  # type: ignore[arg-type]


def check_times(t_s: np.ndarray, duration_s: float) -> None:
    """Sample times must be finite and inside [0, duration_s] (tolerance 1e-9 relative)."""
    if not np.all(np.isfinite(t_s)):
        raise ValueError("sample times must be finite")
    tol = 1e-9 * max(1.0, duration_s)
    if t_s.size and (t_s.min() < -tol or t_s.max() > duration_s + tol):
        bad = t_s[(t_s < -tol) | (t_s > duration_s + tol)][0]
        raise ValueError(f"sample time {float(bad)!r} s outside [0, {duration_s}] s")

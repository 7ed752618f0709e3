"""Argument checks and output arrays shared by the 1-D time laws of
:mod:`ucpr_gym.planning.profiles`."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "FloatArray",
    "ProfileOutput",
    "finite_value",
    "positive_value",
    "profile_output",
    "relative_times",
]

FloatArray = NDArray[np.float64]
ProfileOutput = tuple[FloatArray, FloatArray, FloatArray, FloatArray]


def finite_value(name: str, value: float) -> float:
    """``value`` as a float if it is finite, else ValueError naming it (a profile parameter)."""
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return value


def positive_value(name: str, value: float) -> float:
    """``value`` as a float if it is finite and > 0, else ValueError naming it."""
    value = finite_value(name, value)
    if value <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return value


def relative_times(t: ArrayLike, duration_s: float) -> FloatArray:
    """Times relative to a profile's start, validated against [0, duration_s] (tolerance
    1e-9*max(1, T); NaN is outside) and clipped to it.

    Raises:
        ValueError: a time outside the range (the message gives the first one).
    """
    t_arr = np.asarray(t, dtype=np.float64)
    tol = 1e-9 * max(1.0, duration_s)
    bad = ~((t_arr >= -tol) & (t_arr <= duration_s + tol))  # also catches NaN
    if np.any(bad):
        bad_t = float(t_arr[bad].flat[0])
        raise ValueError(f"time t={bad_t!r} s is outside the allowed range [0, {duration_s!r}] s")
    return np.clip(t_arr, 0.0, duration_s)


def profile_output(p: ArrayLike, v: ArrayLike, a: ArrayLike, j: ArrayLike) -> ProfileOutput:
    """A profile's ``(p, v, a, j)`` as float64 arrays (0-d for scalar times, not numpy
    scalars)."""
    return (
        np.asarray(p, dtype=np.float64),
        np.asarray(v, dtype=np.float64),
        np.asarray(a, dtype=np.float64),
        np.asarray(j, dtype=np.float64),
    )

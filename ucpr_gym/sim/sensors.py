"""Sensor readings: tension load cells, motion capture of the end-effector, mast encoders.

Gaussian noise with the standard deviations of :class:`~ucpr_gym.settings.SensorParams`,
drawn from the caller's ``numpy.random.Generator`` (the only source of randomness).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ucpr_gym.settings import SensorParams
from ucpr_gym.sim.state import SimState

__all__ = ["SensorReading", "read_sensors", "sensor_noise"]


@dataclass(frozen=True)
class SensorReading:
    """One reading of every sensor (SI units; mast values are offsets from nominal)."""

    time_s: float
    tension_n: np.ndarray
    p_m: np.ndarray
    mast_angle_rad: np.ndarray
    mast_height_m: np.ndarray


def read_sensors(
    state: SimState,
    sensors: SensorParams,
    rng: np.random.Generator | None,
    noise: np.ndarray | None = None,
) -> SensorReading:
    """Readings of ``state`` with noise from ``rng`` (or the drawn ``noise`` (4, 3), one row
    of :func:`sensor_noise`; ``rng`` is then not read).

    Raises:
        ValueError: if a noise level is non-zero and no Generator is given (use
            ``SensorParams.ideal()`` for the zero-noise mode).
    """
    values = (state.tension_n, state.p_m, state.mast_angle_rad, state.mast_height_m)
    if noise is None:
        if rng is None:
            if any(s > 0 for s in _sigmas(sensors)):
                raise ValueError(
                    "read_sensors needs a numpy Generator when noise is non-zero "
                    f"({sensors!r}); use SensorParams.ideal() for no noise"
                )
            return SensorReading(state.time_s, *(np.array(v, dtype=float) for v in values))
        noise = sensor_noise(sensors, rng)
    t, p, a, h = noise
    return SensorReading(state.time_s, values[0] + t, values[1] + p, values[2] + a, values[3] + h)


def sensor_noise(
    sensors: SensorParams, rng: np.random.Generator, n: int | None = None
) -> np.ndarray:
    """The noise of one reading (4, 3), or of ``n`` readings in a row (n, 4, 3): σ times
    standard normal draws, per channel (tension, position, mast angle, mast height) and
    axis, in that order. ``n`` readings draw from ``rng`` what ``n`` calls draw one by one;
    every channel draws, so the stream does not depend on which σ are zero."""
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {rng!r}")
    z = rng.standard_normal((4, 3) if n is None else (n, 4, 3))
    return np.array(_sigmas(sensors))[:, None] * z


def _sigmas(sensors: SensorParams) -> tuple[float, float, float, float]:
    return (
        sensors.tension_noise_n,
        sensors.position_noise_m,
        sensors.mast_angle_noise_rad,
        sensors.mast_height_noise_m,
    )

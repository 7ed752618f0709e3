"""Sensor readings: tension load cells, motion capture of the end-effector, mast encoders.

Gaussian noise with the standard deviations of :class:`~ucpr_gym.settings.SensorParams`,
drawn from the caller's ``numpy.random.Generator`` (the only source of randomness).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ucpr_gym.settings import SensorParams
from ucpr_gym.sim.state import SimState

__all__ = ["SensorReading", "read_sensors"]


@dataclass(frozen=True)
class SensorReading:
    """One reading of every sensor (SI units; mast values are offsets from nominal)."""

    time_s: float
    tension_n: np.ndarray
    p_m: np.ndarray
    mast_angle_rad: np.ndarray
    mast_height_m: np.ndarray


def read_sensors(
    state: SimState, sensors: SensorParams, rng: np.random.Generator | None
) -> SensorReading:
    """Readings of ``state`` with noise from ``rng``.

    Raises:
        ValueError: if a noise level is non-zero and no Generator is given (use
            ``SensorParams.ideal()`` for the zero-noise mode).
    """
    sigmas = (
        sensors.tension_noise_n,
        sensors.position_noise_m,
        sensors.mast_angle_noise_rad,
        sensors.mast_height_noise_m,
    )
    values = (state.tension_n, state.p_m, state.mast_angle_rad, state.mast_height_m)
    if rng is None:
        if any(s > 0 for s in sigmas):
            raise ValueError(
                "read_sensors needs a numpy Generator when noise is non-zero "
                f"({sensors!r}); use SensorParams.ideal() for no noise"
            )
        noisy = [np.array(v, dtype=float) for v in values]
    else:
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy.random.Generator, got {rng!r}")
        # Every channel draws its noise, so the stream does not depend on which σ are zero.
        noisy = [v + s * rng.standard_normal(3) for v, s in zip(values, sigmas, strict=True)]
    return SensorReading(state.time_s, *noisy)

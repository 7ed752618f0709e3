"""The mast set-point law (vectorised): rate- and acceleration-limited, never overshooting.

A set-point moves towards its target and brakes in time to stop on it: the velocity demand is
``sign(e)·min(rate_max, sqrt(2·accel_max·|e|))`` for the error ``e = target − pos``, the
velocity changes by at most accel_max·dt per step, and a step that would reach or pass the
target (or a residual error below 1e-12 at a velocity the brakes can stop in one step) lands
exactly on it at rest. A set-point at rest on its target does not change (docs/physics.md §7).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["ARRIVE_TOLERANCE", "setpoint_step"]

ARRIVE_TOLERANCE = 1e-12
"""An error below this (at a velocity stoppable in one step) counts as arrived."""


def setpoint_step(
    pos: ArrayLike,
    vel: ArrayLike,
    target: ArrayLike,
    rate_max: ArrayLike,
    accel_max: ArrayLike,
    dt_s: float,
) -> tuple[np.ndarray, np.ndarray]:
    """One step of every set-point towards its target (any broadcastable shapes).

    Returns:
        New arrays ``(pos, vel)``; the inputs are not modified.
    """
    p = np.asarray(pos, dtype=float)
    v0 = np.asarray(vel, dtype=float)
    tgt = np.asarray(target, dtype=float)
    a = np.asarray(accel_max, dtype=float)
    e = tgt - p
    adt = a * dt_s
    # Velocity that still lets the set-point stop on the target (after this step).
    vd = np.copysign(np.minimum(rate_max, np.sqrt(2.0 * a * np.abs(e))), e)
    v = v0 + np.maximum(-adt, np.minimum(adt, vd - v0))
    step = v * dt_s
    arrive = (
        ((e > 0) & (step >= e))
        | ((e < 0) & (step <= e))
        | ((np.abs(e) < ARRIVE_TOLERANCE) & (np.abs(v) <= adt))
    )
    rest = (e == 0.0) & (v0 == 0.0)
    new_p = np.where(rest, p, np.where(arrive, tgt, p + step))
    new_v = np.where(rest, v0, np.where(arrive, 0.0, v))
    return new_p, new_v

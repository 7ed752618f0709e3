"""The winch law (vectorised): a velocity-servoed drum whose position is the rest length.

The drum velocity demand is ``(c − L0)/τ`` (a first-order lag of time constant τ towards the
command c; ``τ < dt`` acts as ``τ = dt``: the drum tries to reach the command in one step),
clipped to ±rate_max; the drum velocity changes by at most accel_max·dt per step; then
``L0 += v·dt``. Away from the limits L0 is exactly a first-order lag of c, so a feedforward
``c = L0_des + τ·dL0_des/dt`` cancels it (docs/physics.md §6).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["winch_step"]


def winch_step(
    rest_length_m: ArrayLike,
    drum_rate_m_s: ArrayLike,
    command_m: ArrayLike,
    rate_max_m_s: ArrayLike,
    accel_max_m_s2: ArrayLike,
    lag_s: ArrayLike,
    dt_s: float,
) -> tuple[np.ndarray, np.ndarray]:
    """One step of every winch towards its command (any broadcastable shapes).

    Returns:
        New arrays ``(rest_length_m, drum_rate_m_s)``; the inputs are not modified.
    """
    l0 = np.asarray(rest_length_m, dtype=float)
    v = np.asarray(drum_rate_m_s, dtype=float)
    vmax = np.asarray(rate_max_m_s, dtype=float)
    adt = np.asarray(accel_max_m_s2, dtype=float) * dt_s
    gain = 1.0 / np.maximum(np.asarray(lag_s, dtype=float), dt_s)
    vd = np.minimum(np.maximum((np.asarray(command_m, dtype=float) - l0) * gain, -vmax), vmax)
    v = v + np.minimum(np.maximum(vd - v, -adt), adt)
    return l0 + v * dt_s, v

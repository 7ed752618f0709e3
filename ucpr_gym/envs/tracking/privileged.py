"""What a critic may know that a deployable policy does not: an episode's draw as features.

``UCPR-v0`` hides the robot it simulates (:class:`~ucpr_gym.envs.randomization.EpisodeDomain`:
payload, cable stiffness and damping, winch lag, mast calibration offsets, winch vibration).
An *asymmetric* actor-critic (Pinto et al., 2018) lets the value function read it in training
while the actor reads only the observation, so that the advantage of an action is not buried
under the return's spread across draws. :func:`privileged_features` is that draw at one time,
as :data:`PRIVILEGED_NAMES` in this order, each in a unit where one draw of the default
randomisation is of order one:

| entries | meaning | unit |
|---|---|---|
| ``mass``, ``stiffness``, ``damping``, ``winch_lag`` | the robot's, relative to nominal | − 1 |
| ``angle_offset_<i>`` | mast angle calibration offset | mrad |
| ``height_offset_<i>`` | mast height calibration offset | mm |
| ``vibration_sin_<i>``, ``vibration_cos_<i>`` | a·sin θ, a·cos θ, θ = 2π f t + φ | mm |
| ``vibration_freq_<i>`` | f | 10 Hz |

(the vibration pair is the winch length disturbance now and its quadrature, so that a linear
read-out sees where the vibration is in its cycle). Pure numpy; no state.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ucpr_gym.envs.randomization import EpisodeDomain
from ucpr_gym.params import RobotParams

__all__ = ["N_PRIVILEGED", "PRIVILEGED_NAMES", "privileged_features"]

PRIVILEGED_NAMES: tuple[str, ...] = (
    ("mass", "stiffness", "damping", "winch_lag")
    + tuple(f"angle_offset_{i}" for i in range(3))
    + tuple(f"height_offset_{i}" for i in range(3))
    + tuple(f"vibration_sin_{i}" for i in range(3))
    + tuple(f"vibration_cos_{i}" for i in range(3))
    + tuple(f"vibration_freq_{i}" for i in range(3))
)
N_PRIVILEGED = len(PRIVILEGED_NAMES)


def _relative(value: float, nominal: float) -> float:
    return value / nominal - 1.0 if nominal else value


def privileged_features(
    domains: Sequence[EpisodeDomain], nominal: RobotParams, t_s: np.ndarray
) -> np.ndarray:
    """``(len(domains), N_PRIVILEGED)`` float32: each draw at its time ``t_s[i]`` (seconds
    since its episode began), in the order and units of the module docstring."""
    t = np.asarray(t_s, dtype=float).reshape(-1)
    if t.shape[0] != len(domains):
        raise ValueError(f"t_s has {t.shape[0]} times for {len(domains)} domains")
    out = np.empty((len(domains), N_PRIVILEGED), dtype=np.float64)
    for i, d in enumerate(domains):
        r = d.robot
        theta = 2 * np.pi * d.vibration_freq_hz * t[i] + d.vibration_phase_rad
        amp_mm = 1e3 * np.asarray(d.vibration_amplitude_m, dtype=float)
        out[i, :4] = (
            _relative(r.end_effector_mass_kg, nominal.end_effector_mass_kg),
            _relative(r.cable.stiffness_ea_n, nominal.cable.stiffness_ea_n),
            _relative(r.cable.damping_n_s_m, nominal.cable.damping_n_s_m),
            _relative(r.winch.lag_s, nominal.winch.lag_s),
        )
        out[i, 4:7] = 1e3 * np.asarray(d.mast_angle_offset_rad, dtype=float)
        out[i, 7:10] = 1e3 * np.asarray(d.mast_height_offset_m, dtype=float)
        out[i, 10:13] = amp_mm * np.sin(theta)
        out[i, 13:16] = amp_mm * np.cos(theta)
        out[i, 16:19] = np.asarray(d.vibration_freq_hz, dtype=float) / 10.0
    return out.astype(np.float32)

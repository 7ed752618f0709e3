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

__all__ = ["N_PRIVILEGED", "PRIVILEGED_NAMES", "PrivilegedFeatures", "privileged_features"]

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


def _draw_rows(
    domains: Sequence[EpisodeDomain], nominal: RobotParams
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The time-free entries (n, N_PRIVILEGED; vibration pair zero) and each draw's vibration
    amplitude in mm, frequency (Hz) and phase (rad), (n, 3) each."""
    n = len(domains)
    rows, amp_mm, freq_hz, phase = np.zeros((n, N_PRIVILEGED)), *np.zeros((3, n, 3))
    for i, d in enumerate(domains):
        r = d.robot
        rows[i, :4] = (
            _relative(r.end_effector_mass_kg, nominal.end_effector_mass_kg),
            _relative(r.cable.stiffness_ea_n, nominal.cable.stiffness_ea_n),
            _relative(r.cable.damping_n_s_m, nominal.cable.damping_n_s_m),
            _relative(r.winch.lag_s, nominal.winch.lag_s),
        )
        rows[i, 4:7] = 1e3 * np.asarray(d.mast_angle_offset_rad, dtype=float)
        rows[i, 7:10] = 1e3 * np.asarray(d.mast_height_offset_m, dtype=float)
        freq_hz[i] = d.vibration_freq_hz
        rows[i, 16:19] = freq_hz[i] / 10.0
        amp_mm[i] = 1e3 * np.asarray(d.vibration_amplitude_m, dtype=float)
        phase[i] = d.vibration_phase_rad
    return rows, amp_mm, freq_hz, phase


def _at(
    rows: np.ndarray, amp_mm: np.ndarray, freq_hz: np.ndarray, phase: np.ndarray, t: np.ndarray
) -> np.ndarray:
    theta = 2 * np.pi * freq_hz * t[:, None] + phase
    out = rows.copy()
    out[:, 10:13] = amp_mm * np.sin(theta)
    out[:, 13:16] = amp_mm * np.cos(theta)
    return out.astype(np.float32)


def privileged_features(
    domains: Sequence[EpisodeDomain], nominal: RobotParams, t_s: np.ndarray
) -> np.ndarray:
    """``(len(domains), N_PRIVILEGED)`` float32: each draw at its time ``t_s[i]`` (seconds
    since its episode began), in the order and units of the module docstring."""
    t = np.asarray(t_s, dtype=float).reshape(-1)
    if t.shape[0] != len(domains):
        raise ValueError(f"t_s has {t.shape[0]} times for {len(domains)} domains")
    return _at(*_draw_rows(domains, nominal), t)


class PrivilegedFeatures:
    """:func:`privileged_features` of N sub-envs, each draw's time-free entries computed once
    (when its domain object first appears) instead of at every step: the same numbers."""

    def __init__(self, nominal: RobotParams, n: int):
        self.nominal = nominal
        self._seen: list[EpisodeDomain | None] = [None] * n
        self._rows = np.zeros((n, N_PRIVILEGED))
        self._amp, self._freq, self._phase = np.zeros((3, n, 3))

    def __call__(self, domains: Sequence[EpisodeDomain], t_s: np.ndarray) -> np.ndarray:
        if len(domains) != len(self._seen):
            raise ValueError(f"{len(domains)} domains for {len(self._seen)} sub-envs")
        new = [i for i, d in enumerate(domains) if d is not self._seen[i]]
        if new:
            rows = _draw_rows([domains[i] for i in new], self.nominal)
            stores = (self._rows, self._amp, self._freq, self._phase)
            for store, value in zip(stores, rows, strict=True):
                store[new] = value
            for i in new:
                self._seen[i] = domains[i]
        t = np.asarray(t_s, dtype=float).reshape(-1)
        return _at(self._rows, self._amp, self._freq, self._phase, t)

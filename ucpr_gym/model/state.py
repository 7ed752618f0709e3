"""The physical state of the UCPR: the fields every simulator reports.

:class:`RobotState` is the one definition of these fields; the PyBullet simulator's
:class:`ucpr_gym.sim.state.SimState` (one robot, with the time) and the batched backend's
:class:`ucpr_gym.batched.state.BatchState` (N robots on a leading axis) extend it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["RobotState"]


@dataclass(frozen=True)
class RobotState:
    """The true state (SI units; mast values are offsets Δθ_i, ΔH_i from nominal).

    Shapes are those of one robot; a batch of robots has them behind a leading axis.

    Attributes:
        p_m, v_m_s: (3,) end-effector position and velocity.
        mast_angle_rad, mast_height_m: (3,) mast offsets Δθ_i, ΔH_i.
        mast_angle_rate_rad_s, mast_height_rate_m_s: (3,) their rates.
        pulley_m: (3, 3) pulley (cable exit) points A_i (cable, xyz).
        cable_length_m: (3,) actual (stretched) cable lengths |A_i − B_i|.
        rest_length_m, winch_rate_m_s: (3,) the winches' rest lengths L0 and their rates.
        tension_n: (3,) the cable law's tensions at this state.
        mast_torque_n_m, mast_force_n: (3,) the mast motors' efforts.
    """

    p_m: np.ndarray
    v_m_s: np.ndarray
    mast_angle_rad: np.ndarray
    mast_height_m: np.ndarray
    mast_angle_rate_rad_s: np.ndarray
    mast_height_rate_m_s: np.ndarray
    pulley_m: np.ndarray
    cable_length_m: np.ndarray
    rest_length_m: np.ndarray
    winch_rate_m_s: np.ndarray
    tension_n: np.ndarray
    mast_torque_n_m: np.ndarray
    mast_force_n: np.ndarray

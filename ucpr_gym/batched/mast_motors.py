"""Mast joints of the batched physics: Bullet's joint motors (``POSITION_CONTROL``) holding or
moving the masts against the cable forces, and the efforts they report.

A part of :class:`ucpr_gym.batched.physics.BatchedUcpr`: the motor gains, the per-robot joint
masses and impulse limits, and the impulse of the last substep.
"""

from __future__ import annotations

import numpy as np

from ucpr_gym.params import RobotParams
from ucpr_gym.settings import ActuatorParams

__all__ = ["MastMotors"]


def generalised_forces(pulley_m: np.ndarray, d: np.ndarray, k: np.ndarray) -> np.ndarray:
    """Cable efforts on the mast joints (N, 6): ``τ_θ = (A × F)_z``, ``f_H = F_z``, for cable
    vectors ``d`` (N, cable, xyz, end-effector to pulley) and ``k`` = tension / length (N, 3)."""
    a = pulley_m
    tau = -k * (a[:, :, 0] * d[:, :, 1] - a[:, :, 1] * d[:, :, 0])
    return np.concatenate([tau, -k * d[:, :, 2]], axis=1)


class MastMotors:
    """The six mast-joint motors of N robots (θ1..3 then H1..3).

    A mast joint is a point mass m_c at radius R (``I_θ = m_c R²``), the cylinder under gravity.
    """

    def __init__(self, num_envs: int, actuators: ActuatorParams, dt_s: float):
        n = num_envs
        self.dt_s = dt_s
        self.kp, self.kd = actuators.mast_position_gain, actuators.mast_velocity_gain
        # With k_d = 1 a motor at rest on its target cancels any force below its limit exactly.
        self.exact_hold = self.kd == 1.0
        # per-robot constants (set_robot)
        self.mass = np.zeros((n, 6))  # I_θ (kg m²), m_c (kg)
        self.inv_mass = np.zeros((n, 6))
        self.gravity = np.zeros((n, 6))  # 0 for the angles, g for the heights (m/s²)
        self.impulse_max = np.zeros((n, 6))  # torque / force limit · dt
        self._hold_bound_n: float | None = None  # cache of hold_bound_n (None: stale)
        # the last substep
        self.impulse = np.zeros((n, 6))
        self.impulse_valid = True  # False: the masts were held, efforts() computes it

    def set_robot(self, i: int, robot: RobotParams) -> None:
        """Robot ``i``'s joint masses and limits from its parameters."""
        self._hold_bound_n = None
        m_c, g = robot.mast_mass_kg, robot.gravity_m_s2
        inertia = m_c * robot.base_radius_m**2
        self.mass[i] = [inertia] * 3 + [m_c] * 3
        self.inv_mass[i] = 1.0 / self.mass[i]
        self.gravity[i] = [0.0] * 3 + [g] * 3
        m = robot.mast
        self.impulse_max[i] = np.array([m.torque_max_n_m] * 3 + [m.force_max_n] * 3) * self.dt_s

    def hold_bound_n(self, radius_m: np.ndarray) -> float:
        """Tension above which a motor could reach its force limit while holding a mast
        (``radius_m`` (N, 1): the robots' base radii)."""
        if self._hold_bound_n is None:
            dt, imax = self.dt_s, self.impulse_max
            self._hold_bound_n = min(
                float(np.min(imax[:, :3] / (dt * radius_m))),
                float(np.min(imax[:, 3:] / dt - self.mass[:, 3:] * self.gravity[:, 3:])),
            )
        return self._hold_bound_n

    def act(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        sp_pos: np.ndarray,
        sp_vel: np.ndarray,
        pulley_m: np.ndarray,
        d: np.ndarray,
        k: np.ndarray,
    ) -> np.ndarray:
        """One substep of the joints at ``q``, ``qd`` (N, 6) towards the set-points under the
        cable forces (:func:`generalised_forces` of ``pulley_m``, ``d``, ``k``): the new rates.

        After the external forces have updated the rate to ``q̇'``, the motor applies the
        impulse ``clip(m·(v* − q̇'), ±F_max·dt)`` towards
        ``v* = k_p·(q* − q)/dt + q̇' + k_d·(q̇* − q̇')`` (``btMultiBodyJointMotor``).
        """
        dt = self.dt_s
        forces = generalised_forces(pulley_m, d, k)
        qd1 = qd + dt * (forces * self.inv_mass - self.gravity)
        target = self.kp * (sp_pos - q) / dt + qd1 + self.kd * (sp_vel - qd1)
        imp = np.clip((target - qd1) * self.mass, -self.impulse_max, self.impulse_max)
        self.impulse = imp
        self.impulse_valid = True
        return np.where(np.abs(imp) < self.impulse_max, target, qd1 + imp * self.inv_mass)

    def hold(self) -> None:
        """The masts were held at rest this substep (the impulse is left to :meth:`efforts`)."""
        self.impulse_valid = False

    def efforts(self, pulley_m: np.ndarray, d: np.ndarray, k: np.ndarray) -> np.ndarray:
        """The efforts of the last substep (N, 6): impulse / dt (``pulley_m``, ``d``, ``k``
        of that substep give the cable forces if the masts were held at rest)."""
        if not self.impulse_valid:
            # Holding masts at rest: the impulse cancels the external forces exactly.
            forces = generalised_forces(pulley_m, d, k)
            qd1 = self.dt_s * (forces * self.inv_mass - self.gravity)
            self.impulse = np.clip(-qd1 * self.mass, -self.impulse_max, self.impulse_max)
            self.impulse_valid = True
        return self.impulse / self.dt_s

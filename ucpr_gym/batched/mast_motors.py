"""Mast joints of the batched physics: Bullet's joint motors (``POSITION_CONTROL``) holding or
moving the masts against the cable forces, and the efforts they report."""

from __future__ import annotations

import numpy as np

__all__ = ["MastMotors"]


class MastMotors:
    """Mast-motor model of :class:`ucpr_gym.batched.physics.BatchedUcpr`."""

    def _generalised_forces(self, d: np.ndarray, k: np.ndarray) -> np.ndarray:
        """Cable efforts on the mast joints (N, 6): ``τ_θ = (A × F)_z``, ``f_H = F_z``."""
        a = self._pulley
        tau = -k * (a[:, :, 0] * d[:, :, 1] - a[:, :, 1] * d[:, :, 0])
        return np.concatenate([tau, -k * d[:, :, 2]], axis=1)

    def _mast_dynamics(self, d: np.ndarray, k: np.ndarray) -> None:
        """Mast joints: external forces, Bullet's joint-motor impulse, position update."""
        dt = self.dt
        qd1 = self.qd + dt * (self._generalised_forces(d, k) * self.inv_m6 - self.g6)
        target = self.kp * (self.sp_pos - self.q) / dt + qd1 + self.kd * (self.sp_vel - qd1)
        imp = np.clip((target - qd1) * self.m6, -self.imax, self.imax)
        self.impulse = imp
        self._efforts_valid = True
        qd = np.where(np.abs(imp) < self.imax, target, qd1 + imp * self.inv_m6)
        if np.array_equal(qd, self.qd) and not qd.any():
            return
        self.qd = qd
        self.q = self.q + dt * qd
        self._geometry_valid = False
        self._static = False

    def efforts(self) -> np.ndarray:
        """The mast motor efforts of the last substep (N, 6): impulse / dt."""
        if not self._efforts_valid:
            # Holding masts at rest: the impulse cancels the external forces exactly.
            qd1 = self.dt * (self._generalised_forces(self._d, self._k) * self.inv_m6 - self.g6)
            self.impulse = np.clip(-qd1 * self.m6, -self.imax, self.imax)
            self._efforts_valid = True
        return self.impulse / self.dt

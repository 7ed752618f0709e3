"""Containers of the batched physics: the state and step events of N robots, and the
per-robot constants (masses, limits, gains) set from each robot's parameters."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ucpr_gym.model.kinematics import attachment_offsets
from ucpr_gym.params import RobotParams

__all__ = ["BatchEvents", "BatchState", "RobotConstants", "TINY_LINK_MASS_KG"]

TINY_LINK_MASS_KG = 1e-9
"""Mass of the end-effector's X and Y links and of the mast's revolute link in the multibody."""


@dataclass(frozen=True)
class BatchState:
    """The true state of every robot (leading axis N; mast values are offsets)."""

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
    mast_torque_n_m: np.ndarray | None
    mast_force_n: np.ndarray | None


@dataclass(frozen=True)
class BatchEvents:
    """Per robot and cable, over the substeps of one step (as :class:`StepEvents`)."""

    slack: np.ndarray
    overload: np.ndarray
    tension_min_n: np.ndarray
    tension_max_n: np.ndarray
    finite: np.ndarray


class RobotConstants:
    """Per-robot constant arrays of :class:`ucpr_gym.batched.physics.BatchedUcpr`."""

    def _set_robot(self, i: int, robot: RobotParams) -> None:
        self.robots[i] = robot
        self._hold_bound = None
        m_e, m_c, g = robot.end_effector_mass_kg, robot.mast_mass_kg, robot.gravity_m_s2
        self.radius[i] = robot.base_radius_m
        self.theta0[i] = robot.mast_angles_rad
        self.height0[i] = robot.mast_heights_m
        self.offset[i] = attachment_offsets(robot)
        tiny = TINY_LINK_MASS_KG
        self.dt_inv_m[i] = self.dt / np.array([m_e + 2 * tiny, m_e + tiny, m_e])
        self.gravity_dt[i] = (0.0, 0.0, g * self.dt)
        inertia = m_c * robot.base_radius_m**2
        self.m6[i] = [inertia] * 3 + [m_c] * 3
        self.inv_m6[i] = 1.0 / self.m6[i]
        self.g6[i] = [0.0] * 3 + [g] * 3
        m = robot.mast
        self.imax[i] = np.array([m.torque_max_n_m] * 3 + [m.force_max_n] * 3) * self.dt
        c, w = robot.cable, robot.winch
        self.ea[i], self.damp[i], self.t_max[i] = c.stiffness_ea_n, c.damping_n_s_m, c.tension_max_n
        self.w_rate[i], self.w_accel[i], self.w_lag[i] = w.rate_max_m_s, w.accel_max_m_s2, w.lag_s
        act = self.params.actuators
        self.sp_rate[i] = [m.angle_rate_max_rad_s] * 3 + [m.height_rate_max_m_s] * 3
        self.sp_accel[i] = [act.mast_angle_accel_max_rad_s2] * 3 + [
            act.mast_height_accel_max_m_s2
        ] * 3

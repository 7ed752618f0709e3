"""Cable length rates along a trajectory with the masts fixed or moving (winch drum speed and
acceleration), and the mast motion they depend on."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ucpr_gym.model.kinematics import cable_vectors, make_q
from ucpr_gym.params import RobotParams

__all__ = ["MastMotion", "cable_rates"]


@dataclass(frozen=True)
class MastMotion:
    """Mast offsets over the samples: angles Δθ (rad) and heights ΔH (m), their rates and
    accelerations, each (N, 3)."""

    angle_rad: np.ndarray
    angle_rate_rad_s: np.ndarray
    angle_acc_rad_s2: np.ndarray
    height_m: np.ndarray
    height_rate_m_s: np.ndarray
    height_acc_m_s2: np.ndarray


def cable_rates(
    robot: RobotParams,
    p_m: np.ndarray,
    v_m_s: np.ndarray,
    a_m_s2: np.ndarray,
    masts: MastMotion | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cable lengths, rates and accelerations (N, 3) along a trajectory, analytically.

    With l = A − B the cable vector, ``dl/dt = u·l̇`` and ``d²l/dt² = u·l̈ + (|l̇|² − (u·l̇)²)/l``,
    where ``B`` moves with the end-effector and ``A`` with the mast (angle about the base centre,
    height along the mast).
    """
    p = np.asarray(p_m, dtype=float)
    if masts is None:
        q = make_q(p)
        a_dot = np.zeros((len(p), 3, 3))
        a_ddot = np.zeros((len(p), 3, 3))
    else:
        q = make_q(p, masts.angle_rad, masts.height_m)
        ang = np.asarray(robot.mast_angles_rad) + masts.angle_rad
        r = robot.base_radius_m
        w, wd = masts.angle_rate_rad_s, masts.angle_acc_rad_s2
        c, s = np.cos(ang), np.sin(ang)
        a_dot = np.stack([-r * s * w, r * c * w, masts.height_rate_m_s], axis=-1)
        a_ddot = np.stack(
            [-r * c * w**2 - r * s * wd, -r * s * w**2 + r * c * wd, masts.height_acc_m_s2],
            axis=-1,
        )
    d = cable_vectors(robot, q)
    length = np.linalg.norm(d, axis=-1)
    u = d / length[..., None]
    d_dot = a_dot - np.asarray(v_m_s, dtype=float)[:, None, :]
    d_ddot = a_ddot - np.asarray(a_m_s2, dtype=float)[:, None, :]
    l_dot = np.sum(u * d_dot, axis=-1)
    l_ddot = np.sum(u * d_ddot, axis=-1) + (np.sum(d_dot**2, axis=-1) - l_dot**2) / length
    return length, l_dot, l_ddot

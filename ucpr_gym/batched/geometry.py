"""Pulley geometry of the batched physics: where the cables leave the masts of N robots.

A part of :class:`ucpr_gym.batched.physics.BatchedUcpr`: the per-robot constants the pulleys
depend on and the pulleys at the current mast state, kept until the masts move.
"""

from __future__ import annotations

import numpy as np

from ucpr_gym.model.kinematics import attachment_offsets
from ucpr_gym.params import RobotParams

__all__ = ["PulleyGeometry"]


class PulleyGeometry:
    """The pulleys A_i of N robots (``A_i = [R cos(θ_i+Δθ_i), R sin(θ_i+Δθ_i), H_i+ΔH_i]``).

    :meth:`update` recomputes them from the mast state; the owner sets ``valid = False``
    whenever the masts move or a robot's parameters change.
    """

    def __init__(self, num_envs: int):
        n = num_envs
        # per-robot constants (set_robot)
        self.radius_m = np.zeros((n, 1))  # base radius R
        self.angle0_rad = np.zeros((n, 3))  # nominal mast angles θ_i
        self.height0_m = np.zeros((n, 3))  # nominal mast heights H_i
        self.offset_m = np.zeros((n, 3, 3))  # attachment offsets r_Bi (robot, cable, xyz)
        # at the mast state of the last update (robot, cable, xyz)
        self.pulley_m = np.zeros((n, 3, 3))  # A
        self.minus_offset_m = np.zeros((n, 3, 3))  # A − r_B
        self.velocity_m_s = np.zeros((n, 3, 3))  # dA/dt
        self.valid = False  # the three arrays above are those of the current mast state

    def set_robot(self, i: int, robot: RobotParams) -> None:
        """Robot ``i``'s constants from its parameters."""
        self.radius_m[i] = robot.base_radius_m
        self.angle0_rad[i] = robot.mast_angles_rad
        self.height0_m[i] = robot.mast_heights_m
        self.offset_m[i] = attachment_offsets(robot)
        self.valid = False

    def update(self, q: np.ndarray, qd: np.ndarray) -> None:
        """The pulleys and their velocities at mast offsets ``q`` and rates ``qd`` (N, 6)."""
        ang = self.angle0_rad + q[:, :3]
        ax, ay = self.radius_m * np.cos(ang), self.radius_m * np.sin(ang)
        az = self.height0_m + q[:, 3:]
        pulley = self.pulley_m
        pulley[:, :, 0], pulley[:, :, 1], pulley[:, :, 2] = ax, ay, az
        np.subtract(pulley, self.offset_m, out=self.minus_offset_m)
        w = qd[:, :3]
        adot = self.velocity_m_s
        adot[:, :, 0], adot[:, :, 1], adot[:, :, 2] = -ay * w, ax * w, qd[:, 3:]
        self.valid = True

"""The cables, winches and mast set-points of one simulated robot (plain floats, no pybullet).

:class:`Cables` holds what the substep loop runs on besides PyBullet: per-cable constants
(nominal mast angle and height, attachment offset, the two mast joints), the cable law's
parameters, the :class:`~ucpr_gym.sim.actuators.WinchBank` whose drum positions are the rest
lengths, the mast :class:`~ucpr_gym.sim.actuators.SetpointBank`, the mast motor limits and
gains, and the last winch command.
"""

from __future__ import annotations

import math

import numpy as np

from ucpr_gym.laws.cable import cable_tension_n, prestretched_rest_length_m
from ucpr_gym.laws.mast_limits import MastLimits
from ucpr_gym.model.dynamics import solve_tensions
from ucpr_gym.model.kinematics import attachment_offsets, make_q
from ucpr_gym.params import RobotParams
from ucpr_gym.settings import SimParams
from ucpr_gym.sim.actuators import SetpointBank, WinchBank
from ucpr_gym.sim.joints import MAST_ANGLE_JOINTS, MAST_HEIGHT_JOINTS
from ucpr_gym.sim.state import ControlState, SimState, check_mast_offsets

__all__ = ["CableAnchor", "Cables"]

CableAnchor = tuple[float, float, float, float, float, int, int]
"""Per cable: nominal mast angle θ_i, height H_i, attachment offset (x, y, z), and the joint
indices of its mast's angle and height."""


class Cables:
    """The cable, winch and mast-servo state of ``robot`` under ``params``.

    Attributes:
        robot: the simulated parameters.
        base_radius_m, stiffness_ea_n, damping_n_s_m: constants of the cable geometry and law.
        anchors: one :data:`CableAnchor` per cable.
        winch: the winches (``winch.l0_m`` are the rest lengths).
        mast: the mast set-points (order θ1..3, H1..3).
        motor_forces, position_gains, velocity_gains: mast position-servo settings (6,).
        command_m: the last winch command triple.
    """

    def __init__(self, robot: RobotParams, params: SimParams):
        self.robot = robot
        dt = params.physics_dt_s
        w, m, a = robot.winch, robot.mast, params.actuators
        self.base_radius_m = robot.base_radius_m
        self.stiffness_ea_n = robot.cable.stiffness_ea_n
        self.damping_n_s_m = robot.cable.damping_n_s_m
        off = attachment_offsets(robot)
        self.anchors: tuple[CableAnchor, ...] = tuple(
            (th, h, float(off[i, 0]), float(off[i, 1]), float(off[i, 2]), ja, jh)
            for i, (th, h, ja, jh) in enumerate(
                zip(
                    robot.mast_angles_rad,
                    robot.mast_heights_m,
                    MAST_ANGLE_JOINTS,
                    MAST_HEIGHT_JOINTS,
                    strict=True,
                )
            )
        )
        self.winch = WinchBank(w.rate_max_m_s, w.accel_max_m_s2, w.lag_s, dt)
        limits = MastLimits.from_params(robot, a)
        self.mast = SetpointBank(limits.rate.tolist(), limits.accel.tolist(), dt)
        self.motor_forces = [m.torque_max_n_m] * 3 + [m.force_max_n] * 3
        self.position_gains = [a.mast_position_gain] * 6
        self.velocity_gains = [a.mast_velocity_gain] * 6
        self.command_m = [0.0, 0.0, 0.0]

    def lengths(self, p_m, mast_angle_rad, mast_height_m) -> list[float]:
        """Geometric cable lengths at end-effector position ``p_m`` and mast offsets."""
        R = self.base_radius_m
        out = []
        for (th, h, ox, oy, oz, _, _), a, dh in zip(
            self.anchors, mast_angle_rad, mast_height_m, strict=True
        ):
            dx = R * math.cos(th + a) - p_m[0] - ox
            dy = R * math.sin(th + a) - p_m[1] - oy
            dz = h + dh - p_m[2] - oz
            out.append(math.sqrt(dx * dx + dy * dy + dz * dz))
        return out

    def static_rest_lengths(self, p_m, mast_angle_rad, mast_height_m) -> list[float]:
        """Rest lengths that hold the robot at rest at this pose: ``L0 = L/(1 + T/EA)`` with T
        the static 3x3 solution.

        Raises:
            ValueError: if the cables cannot hold the pose (a static tension ≤ 0).
        """
        q = make_q(np.array(p_m), np.array(mast_angle_rad), np.array(mast_height_m))
        tension = solve_tensions(self.robot, q, np.zeros(9))
        if not np.all(np.isfinite(tension)) or np.any(tension <= 0):
            raise ValueError(
                f"p_m={list(p_m)!r} with mast offsets {list(mast_angle_rad)!r} rad, "
                f"{list(mast_height_m)!r} m cannot be held by the cables (static tensions "
                f"{np.round(tension, 3).tolist()!r} N must be > 0)"
            )
        length = self.lengths(p_m, mast_angle_rad, mast_height_m)
        return prestretched_rest_length_m(length, tension, self.stiffness_ea_n).tolist()

    def reset(self, rest_length_m: list[float], mast: tuple[float, ...]) -> None:
        """Winches at rest at ``rest_length_m`` (also the command), masts at rest at ``mast``."""
        self.winch.reset(rest_length_m)
        self.command_m = list(rest_length_m)
        self.mast.reset(mast)

    def hold_commands(self, cmd: list[float], n: int, interpolate: bool) -> list:
        """Per-substep winch commands for ``n`` substeps towards ``cmd`` (held, or ramped
        linearly from the last command); ``cmd`` becomes the last command."""
        if interpolate:  # p + (k + 1)/n · (cmd − p), k = 0 … n − 1
            p0, p1, p2 = self.command_m
            d0, d1, d2 = cmd[0] - p0, cmd[1] - p1, cmd[2] - p2
            cmds = [
                (p0 + f * d0, p1 + f * d1, p2 + f * d2) for f in [(k + 1) / n for k in range(n)]
            ]
        else:
            cmds = [cmd] * n
        self.command_m = cmd
        return cmds

    def set_mast_targets(self, mast_angle_rad: object | None, mast_height_m: object | None) -> None:
        """New mast targets (offsets within travel; None keeps the current ones).

        Raises:
            ValueError: non-finite targets or beyond the travel (nothing changes).
        """
        m = self.robot.mast
        ang = (
            None
            if mast_angle_rad is None
            else check_mast_offsets(mast_angle_rad, "mast_angle_rad", m)
        )
        hgt = (
            None if mast_height_m is None else check_mast_offsets(mast_height_m, "mast_height_m", m)
        )
        if ang is not None or hgt is not None:
            tgt = self.mast.target
            self.mast.set_target((*(ang or tgt[:3]), *(hgt or tgt[3:])))

    def read_state(self, joints: tuple, time_s: float) -> SimState:
        """The state for PyBullet joint states ``joints`` (as ``getJointStates`` returns them,
        in joint order): pulleys, cable lengths, the cable law's tensions, the winches."""
        js = joints
        pulley, length, tension = self.measure(js)
        return SimState(
            time_s=time_s,
            p_m=np.array([js[0][0], js[1][0], js[2][0]]),
            v_m_s=np.array([js[0][1], js[1][1], js[2][1]]),
            mast_angle_rad=np.array([js[j][0] for j in MAST_ANGLE_JOINTS]),
            mast_height_m=np.array([js[j][0] for j in MAST_HEIGHT_JOINTS]),
            mast_angle_rate_rad_s=np.array([js[j][1] for j in MAST_ANGLE_JOINTS]),
            mast_height_rate_m_s=np.array([js[j][1] for j in MAST_HEIGHT_JOINTS]),
            pulley_m=np.array(pulley),
            cable_length_m=np.array(length),
            rest_length_m=np.array(self.winch.l0_m),
            winch_rate_m_s=np.array(self.winch.v_m_s),
            tension_n=tension,
            mast_torque_n_m=np.array([js[j][3] for j in MAST_ANGLE_JOINTS]),
            mast_force_n=np.array([js[j][3] for j in MAST_HEIGHT_JOINTS]),
        )

    def read_control_state(self, joints: tuple, time_s: float) -> ControlState:
        """The fields of :meth:`read_state` a control loop reads, computed the same way."""
        js = joints
        pulley, _, tension = self.measure(js)
        return ControlState(
            time_s,
            np.array([js[0][0], js[1][0], js[2][0]]),
            np.array(pulley),
            tension,
            np.array([js[j][0] for j in MAST_ANGLE_JOINTS]),
            np.array([js[j][0] for j in MAST_HEIGHT_JOINTS]),
        )

    def measure(self, joints: tuple) -> tuple[list, list[float], np.ndarray]:
        """Pulley positions, cable lengths and tensions (the cable law) for PyBullet joint
        states ``joints`` (in joint order)."""
        (x, vx, _, _), (y, vy, _, _), (z, vz, _, _) = joints[0], joints[1], joints[2]
        R = self.base_radius_m
        pulley, length, rate = [], [], []
        for th, h, ox, oy, oz, ja, jh in self.anchors:
            a, w = th + joints[ja][0], joints[ja][1]
            hz, hd = h + joints[jh][0], joints[jh][1]
            ax, ay = R * math.cos(a), R * math.sin(a)
            dx, dy, dz = ax - x - ox, ay - y - oy, hz - z - oz
            L = math.sqrt(dx * dx + dy * dy + dz * dz)
            pulley.append((ax, ay, hz))
            length.append(L)
            rate.append((dx * (-ay * w - vx) + dy * (ax * w - vy) + dz * (hd - vz)) / L)
        tension = cable_tension_n(
            length, self.winch.l0_m, rate, self.stiffness_ea_n, self.damping_n_s_m
        )
        return pulley, length, tension

    def get_state(self) -> tuple:
        """Winch, set-point and command state (restored bitwise by :meth:`set_state`)."""
        return self.winch.get_state(), self.mast.get_state(), tuple(self.command_m)

    def set_state(self, state: tuple) -> None:
        winch, mast, cmd = state
        self.winch.set_state(winch)
        self.mast.set_state(mast)
        self.command_m = list(cmd)

"""Batched UCPR physics: N robots stepped at once in numpy (no pybullet).

The same model as :class:`ucpr_gym.sim.UcprSim`, integrated the way PyBullet integrates
that multibody (semi-implicit Euler):

- the end-effector is a point mass on three world-axis prismatic joints; the X joint moves the
  X, Y and Z links (``m_e + 2e-9`` kg, the X and Y links carry 1e-9 kg each), the Y joint the
  Y and Z links (``m_e + 1e-9``), the Z joint ``m_e`` under gravity;
- per substep the cable law (:func:`ucpr_gym.laws.cable_tension_n`, slack included) gives
  the tensions, their sum pulls the end-effector and the equal and opposite pulley forces act
  on the mast joints (``τ_θ = (A × F)_z``, ``f_H = F_z``); a mast joint is a point mass m_c at
  radius R (``I_θ = m_c R²``), the cylinder under gravity;
- the mast joints are held by Bullet's multibody joint motors (``POSITION_CONTROL``): after the
  external forces have updated the joint velocity ``q̇'``, the motor applies the impulse
  ``clip(m·(v* − q̇'), ±F_max·dt)`` towards ``v* = k_p·(q* − q)/dt + q̇' + k_d·(q̇* − q̇')``
  (``btMultiBodyJointMotor``; the mass matrix of these joints is diagonal, so the solver's
  iterations converge in the first one), and reports ``impulse/dt`` as the joint's effort;
- then the positions advance with the new velocities, the winches take one step of
  :func:`ucpr_gym.laws.winch_step` and the mast set-points one of
  :func:`ucpr_gym.laws.setpoint_step`; the motors' targets are the set-points.

While no mast moves and no motor can reach its force limit (the common case of ``UCPR-v0``),
the motors hold the masts exactly, so the pulleys stay put and the substep skips the mast
dynamics (the efforts are then computed from the last substep on demand).
"""

from __future__ import annotations

import math

import numpy as np

from ucpr_gym.batched import kernel
from ucpr_gym.batched.mast_motors import MastMotors
from ucpr_gym.batched.state import (
    TINY_LINK_MASS_KG,
    BatchEvents,
    BatchState,
    RobotConstants,
)
from ucpr_gym.batched.substeps import Substeps
from ucpr_gym.laws import cable_tension_n, prestretched_rest_length_m
from ucpr_gym.model.dynamics import solve_tensions
from ucpr_gym.model.kinematics import attachment_offsets, make_q
from ucpr_gym.params import RobotParams
from ucpr_gym.settings import SimParams

__all__ = ["BACKENDS", "BatchEvents", "BatchState", "BatchedUcpr", "TINY_LINK_MASS_KG"]

BACKENDS = ("auto", "numpy", "numba")


class BatchedUcpr(Substeps, MastMotors, RobotConstants):
    """N simulated UCPRs with per-robot parameters.

    Args:
        num_envs: N.
        robot: parameters every robot starts with (:meth:`reset_one` replaces them per robot).
        params: physics step and actuator settings (shared).
        backend: "numpy", "numba" (the compiled loop of :mod:`ucpr_gym.batched.kernel` while
            the masts are held) or "auto" (numba if it is installed).
    """

    def __init__(
        self,
        num_envs: int,
        robot: RobotParams,
        params: SimParams | None = None,
        backend: str = "auto",
    ):
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
        if backend == "numba" and not kernel.AVAILABLE:
            raise ValueError("backend='numba' needs numba (pip install numba)")
        self.backend = "numba" if backend == "auto" and kernel.AVAILABLE else backend
        self.backend = "numpy" if self.backend == "auto" else self.backend
        self.compiled_steps = 0  # steps run by the compiled loop (diagnostics)
        n = int(num_envs)
        self.num_envs = n
        self.params = SimParams() if params is None else params
        self.dt = self.params.physics_dt_s
        a = self.params.actuators
        self.kp, self.kd = a.mast_position_gain, a.mast_velocity_gain
        z3, z6 = (lambda: np.zeros((n, 3))), (lambda: np.zeros((n, 6)))
        # state
        self.p, self.v, self.q, self.qd = z3(), z3(), z6(), z6()
        self.l0, self.wrate = np.ones((n, 3)), z3()
        self.sp_pos, self.sp_vel, self.sp_target = z6(), z6(), z6()
        self.prev_cmd = np.ones((n, 3))
        self.impulse = z6()
        # per-robot constants
        self.robots: list[RobotParams] = [robot] * n
        self.radius = np.zeros((n, 1))
        self.theta0, self.height0 = z3(), z3()
        self.offset = np.zeros((n, 3, 3))
        self.dt_inv_m = z3()
        self.gravity_dt = z3()
        self.m6, self.inv_m6, self.g6, self.imax = z6(), z6(), z6(), z6()
        self.ea, self.damp, self.t_max = (np.ones((n, 1)) for _ in range(3))
        self.w_rate, self.w_accel, self.w_lag = (np.ones((n, 1)) for _ in range(3))
        self.sp_rate, self.sp_accel = z6(), z6()
        for i in range(n):
            self._set_robot(i, robot)
        # caches of the pulley geometry (valid while the masts do not move)
        self._aoff = np.zeros((n, 3, 3))  # A − attachment offset
        self._pulley = np.zeros((n, 3, 3))
        self._adot = np.zeros((n, 3, 3))
        self._geometry_valid = False
        self._static = True  # no mast moves and every set-point rests on its target
        self._d = np.zeros((n, 3, 3))
        self._k = z3()
        self._efforts_valid = True
        # With k_d = 1 a motor at rest on its target cancels any force below its limit exactly.
        self._exact_hold = self.kd == 1.0

    # --- set-up ------------------------------------------------------------------------------

    def reset_one(
        self,
        i: int,
        robot: RobotParams,
        p_m: np.ndarray,
        mast_angle_rad: np.ndarray,
        mast_height_m: np.ndarray,
    ) -> None:
        """Put robot ``i`` (now with parameters ``robot``) at rest in static equilibrium at
        ``p_m`` with the masts at the given offsets, as :meth:`UcprSim.reset` does.

        Raises:
            ValueError: a pose the cables cannot hold (a static tension ≤ 0); nothing changes.
        """
        p = np.asarray(p_m, dtype=float)
        ang = np.asarray(mast_angle_rad, dtype=float)
        hgt = np.asarray(mast_height_m, dtype=float)
        tension = solve_tensions(robot, make_q(p, ang, hgt), np.zeros(9))
        if not np.all(np.isfinite(tension)) or np.any(tension <= 0):
            raise ValueError(
                f"p_m={p.tolist()!r} with mast offsets {ang.tolist()!r} rad, "
                f"{hgt.tolist()!r} m cannot be held by the cables (static tensions "
                f"{np.round(tension, 3).tolist()!r} N must be > 0)"
            )
        if robot is not self.robots[i]:
            self._set_robot(i, robot)
        length = _lengths(robot, attachment_offsets(robot), p, ang, hgt)
        l0 = prestretched_rest_length_m(length, tension, robot.cable.stiffness_ea_n)
        self.p[i], self.v[i] = p, 0.0
        self.q[i, :3], self.q[i, 3:], self.qd[i] = ang, hgt, 0.0
        self.sp_pos[i], self.sp_vel[i], self.sp_target[i] = self.q[i], 0.0, self.q[i]
        self.l0[i], self.wrate[i], self.prev_cmd[i] = l0, 0.0, l0
        self._geometry_valid = False

    def place_masts(
        self, i: int, robot: RobotParams, mast_angle_rad: np.ndarray, mast_height_m: np.ndarray
    ) -> None:
        """Give robot ``i`` the parameters ``robot`` and put its masts at the given offsets
        (before :meth:`reset_one`, so that :meth:`pulley_minus_offset` sees them)."""
        if robot is not self.robots[i]:
            self._set_robot(i, robot)
        self.q[i, :3], self.q[i, 3:], self.qd[i] = mast_angle_rad, mast_height_m, 0.0
        self._geometry_valid = False

    def pulley_minus_offset(self, idx: np.ndarray) -> np.ndarray:
        """A_i − r_Bi (len(idx), cable, xyz) of the robots ``idx`` at their mast state."""
        if not self._geometry_valid:
            self._update_geometry()
        return self._aoff[idx].copy()

    def set_mast_targets(self, targets: np.ndarray) -> None:
        """New mast targets (N, 6): θ1..3 then H1..3 offsets (within travel: caller's job)."""
        np.copyto(self.sp_target, targets)
        if not np.array_equal(self.sp_target, self.sp_pos):
            self._static = False

    # --- reading -----------------------------------------------------------------------------

    def state(self, efforts: bool = True) -> BatchState:
        """The true state now; tensions from the cable law at this state (fresh arrays).
        Without ``efforts`` the mast efforts are left out (None)."""
        if not self._geometry_valid:
            self._update_geometry()
        d = self._aoff - self.p[:, None, :]
        length = np.sqrt(np.einsum("nij,nij->ni", d, d))
        rate = np.einsum("nij,nij->ni", d, self._adot - self.v[:, None, :]) / length
        t = cable_tension_n(length, self.l0, rate, self.ea, self.damp)
        eff = self.efforts() if efforts else None
        return BatchState(
            p_m=self.p.copy(),
            v_m_s=self.v.copy(),
            mast_angle_rad=self.q[:, :3].copy(),
            mast_height_m=self.q[:, 3:].copy(),
            mast_angle_rate_rad_s=self.qd[:, :3].copy(),
            mast_height_rate_m_s=self.qd[:, 3:].copy(),
            pulley_m=self._pulley.copy(),
            cable_length_m=length,
            rest_length_m=self.l0.copy(),
            winch_rate_m_s=self.wrate.copy(),
            tension_n=t,
            mast_torque_n_m=None if eff is None else eff[:, :3],
            mast_force_n=None if eff is None else eff[:, 3:],
        )


def _lengths(
    robot: RobotParams, offset: np.ndarray, p: np.ndarray, ang: np.ndarray, hgt: np.ndarray
) -> np.ndarray:
    """Cable lengths |A − B| of one robot, in the operation order of ``UcprSim.reset``."""
    r = robot.base_radius_m
    out = []
    for i, (th, h) in enumerate(zip(robot.mast_angles_rad, robot.mast_heights_m, strict=True)):
        dx = r * math.cos(th + ang[i]) - p[0] - offset[i, 0]
        dy = r * math.sin(th + ang[i]) - p[1] - offset[i, 1]
        dz = h + hgt[i] - p[2] - offset[i, 2]
        out.append(math.sqrt(dx * dx + dy * dy + dz * dz))
    return np.array(out)

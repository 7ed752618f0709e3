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
from ucpr_gym.batched.geometry import PulleyGeometry
from ucpr_gym.batched.mast_motors import MastMotors
from ucpr_gym.batched.state import BatchEvents, BatchState
from ucpr_gym.laws import cable_tension_n, prestretched_rest_length_m, setpoint_step, winch_step
from ucpr_gym.model.dynamics import solve_tensions
from ucpr_gym.model.kinematics import attachment_offsets, make_q
from ucpr_gym.params import RobotParams
from ucpr_gym.settings import SimParams

__all__ = ["BACKENDS", "BatchEvents", "BatchState", "BatchedUcpr", "TINY_LINK_MASS_KG"]

BACKENDS = ("auto", "numpy", "numba")

TINY_LINK_MASS_KG = 1e-9
"""Mass of the end-effector's X and Y links and of the mast's revolute link in the multibody."""


class BatchedUcpr:
    """N simulated UCPRs with per-robot parameters.

    Every array has the robots on its leading axis; mast values are offsets from nominal
    (θ1..3 then H1..3 where there are six).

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
        z3, z6 = (lambda: np.zeros((n, 3))), (lambda: np.zeros((n, 6)))
        # state
        self.p, self.v = z3(), z3()  # end-effector position (m), velocity (m/s)
        self.q, self.qd = z6(), z6()  # mast joint offsets (rad, m) and their rates
        self.l0, self.wrate = np.ones((n, 3)), z3()  # winches: rest lengths (m), rates (m/s)
        self.sp_pos, self.sp_vel, self.sp_target = z6(), z6(), z6()  # mast set-points
        self.prev_cmd = np.ones((n, 3))  # the winch commands of the last step (m)
        # per-robot constants (_set_robot)
        self.robots: list[RobotParams] = [robot] * n
        self.dt_inv_m = z3()  # dt / mass moved by each end-effector joint (s/kg)
        self.gravity_dt = z3()  # (0, 0, g·dt) (m/s)
        # cable stiffness EA (N), damping (N s/m), tension limit (N)
        self.ea, self.damp, self.t_max = (np.ones((n, 1)) for _ in range(3))
        # winch rate (m/s) and acceleration (m/s²) limits, lag (s)
        self.w_rate, self.w_accel, self.w_lag = (np.ones((n, 1)) for _ in range(3))
        self.sp_rate, self.sp_accel = z6(), z6()  # mast set-point rate and acceleration limits
        # parts: the pulleys and the mast motors (their own constants and caches)
        self.geometry = PulleyGeometry(n)
        self.motors = MastMotors(n, self.params.actuators, self.dt)
        for i in range(n):
            self._set_robot(i, robot)
        # the last substep: cable vectors end-effector → pulley (N, cable, xyz), tension/length
        self._d = np.zeros((n, 3, 3))
        self._k = z3()
        self._static = True  # no mast moves and every set-point rests on its target

    def _set_robot(self, i: int, robot: RobotParams) -> None:
        """Robot ``i``'s constants from its parameters."""
        self.robots[i] = robot
        self.geometry.set_robot(i, robot)
        self.motors.set_robot(i, robot)
        m_e, g, tiny = robot.end_effector_mass_kg, robot.gravity_m_s2, TINY_LINK_MASS_KG
        self.dt_inv_m[i] = self.dt / np.array([m_e + 2 * tiny, m_e + tiny, m_e])
        self.gravity_dt[i] = (0.0, 0.0, g * self.dt)
        c, w, m = robot.cable, robot.winch, robot.mast
        self.ea[i], self.damp[i], self.t_max[i] = c.stiffness_ea_n, c.damping_n_s_m, c.tension_max_n
        self.w_rate[i], self.w_accel[i], self.w_lag[i] = w.rate_max_m_s, w.accel_max_m_s2, w.lag_s
        act = self.params.actuators
        self.sp_rate[i] = [m.angle_rate_max_rad_s] * 3 + [m.height_rate_max_m_s] * 3
        self.sp_accel[i] = [act.mast_angle_accel_max_rad_s2] * 3 + [
            act.mast_height_accel_max_m_s2
        ] * 3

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
        self.geometry.valid = False

    def place_masts(
        self, i: int, robot: RobotParams, mast_angle_rad: np.ndarray, mast_height_m: np.ndarray
    ) -> None:
        """Give robot ``i`` the parameters ``robot`` and put its masts at the given offsets
        (before :meth:`reset_one`, so that :meth:`pulley_minus_offset` sees them)."""
        if robot is not self.robots[i]:
            self._set_robot(i, robot)
        self.q[i, :3], self.q[i, 3:], self.qd[i] = mast_angle_rad, mast_height_m, 0.0
        self.geometry.valid = False

    def pulley_minus_offset(self, idx: np.ndarray) -> np.ndarray:
        """A_i − r_Bi (len(idx), cable, xyz) of the robots ``idx`` at their mast state."""
        return self._pulleys().minus_offset_m[idx].copy()

    def set_mast_targets(self, targets: np.ndarray) -> None:
        """New mast targets (N, 6): θ1..3 then H1..3 offsets (within travel: caller's job)."""
        np.copyto(self.sp_target, targets)
        if not np.array_equal(self.sp_target, self.sp_pos):
            self._static = False

    # --- reading -----------------------------------------------------------------------------

    def state(self, efforts: bool = True) -> BatchState:
        """The true state now; tensions from the cable law at this state (fresh arrays).
        Without ``efforts`` the mast efforts are left out (None)."""
        geo = self._pulleys()
        d = geo.minus_offset_m - self.p[:, None, :]
        length = np.sqrt(np.einsum("nij,nij->ni", d, d))
        rate = np.einsum("nij,nij->ni", d, geo.velocity_m_s - self.v[:, None, :]) / length
        t = cable_tension_n(length, self.l0, rate, self.ea, self.damp)
        eff = self.efforts() if efforts else None
        return BatchState(
            p_m=self.p.copy(),
            v_m_s=self.v.copy(),
            mast_angle_rad=self.q[:, :3].copy(),
            mast_height_m=self.q[:, 3:].copy(),
            mast_angle_rate_rad_s=self.qd[:, :3].copy(),
            mast_height_rate_m_s=self.qd[:, 3:].copy(),
            pulley_m=geo.pulley_m.copy(),
            cable_length_m=length,
            rest_length_m=self.l0.copy(),
            winch_rate_m_s=self.wrate.copy(),
            tension_n=t,
            mast_torque_n_m=None if eff is None else eff[:, :3],
            mast_force_n=None if eff is None else eff[:, 3:],
        )

    def efforts(self) -> np.ndarray:
        """The mast motor efforts of the last substep (N, 6): impulse / dt."""
        return self.motors.efforts(self.geometry.pulley_m, self._d, self._k)

    def _pulleys(self) -> PulleyGeometry:
        """The pulley geometry at the current mast state."""
        if not self.geometry.valid:
            self.geometry.update(self.q, self.qd)
        return self.geometry

    # --- stepping (semi-implicit Euler, as PyBullet) -----------------------------------------

    def step(self, command_m: np.ndarray, n_substeps: int, interpolate: bool = True) -> BatchEvents:
        """Run ``n_substeps`` physics substeps towards the winch commands (N, 3).

        With ``interpolate`` the commands ramp linearly from the previous ones over the
        substeps (first-order hold), as ``UcprSim.step(..., interpolate=True)``.
        """
        cmd = np.ascontiguousarray(command_m, dtype=float)
        n = int(n_substeps)
        prev = self.prev_cmd
        diff = cmd - prev
        lo = np.full((self.num_envs, 3), np.inf)
        hi = np.full((self.num_envs, 3), -np.inf)
        dt = self.dt
        hold_bound = self.motors.hold_bound_n(self.geometry.radius_m)
        d, k = self._d, self._k
        if self.backend == "numba" and self._static and self.motors.exact_hold:
            events = self._step_compiled(cmd, n, interpolate, hold_bound, lo, hi)
            if events is not None:
                return events
        if self.backend == "numba" and not self._static:
            return self._step_moving_compiled(cmd, n, interpolate, lo, hi)
        f = np.empty((self.num_envs, 3))
        for s in range(n):
            c = prev + ((s + 1) / n) * diff if interpolate else cmd
            geo = self._pulleys()
            np.subtract(geo.minus_offset_m, self.p[:, None, :], out=d)
            length = np.sqrt(np.einsum("nij,nij->ni", d, d))
            if self._static:
                rate = np.einsum("nij,nj->ni", d, self.v)
                np.negative(rate, out=rate)
            else:
                rate = np.einsum("nij,nij->ni", d, geo.velocity_m_s - self.v[:, None, :])
            rate /= length
            t = cable_tension_n(length, self.l0, rate, self.ea, self.damp)
            np.minimum(lo, t, out=lo)
            np.maximum(hi, t, out=hi)
            np.divide(t, length, out=k)
            np.einsum("ni,nij->nj", k, d, out=f)
            if not self._static or not self.motors.exact_hold or t.max() >= hold_bound:
                self._move_masts(geo.pulley_m, d, k)
            else:
                self.motors.hold()
            f *= self.dt_inv_m
            f -= self.gravity_dt
            self.v += f
            self.p += self.v * dt
            self.l0, self.wrate = winch_step(
                self.l0, self.wrate, c, self.w_rate, self.w_accel, self.w_lag, dt
            )
            if not self._static:
                self._setpoint_step()
                self._static = self._at_rest()
        self.prev_cmd = cmd.copy()
        return BatchEvents(
            slack=lo <= 0.0,
            overload=hi > self.t_max,
            tension_min_n=lo,
            tension_max_n=hi,
            finite=np.isfinite(f).all(axis=1),
        )

    def _step_moving_compiled(self, cmd, n, interpolate, lo, hi) -> BatchEvents:
        """All substeps with the masts moving in the compiled loop
        (:func:`~ucpr_gym.batched.kernel.run_moving_substeps`, tested equal to the numpy path)."""
        kernel.step_moving(self, cmd, n, interpolate, lo, hi)
        self._static = self._at_rest()
        return self._compiled_events(cmd, lo, hi)

    def _at_rest(self) -> bool:
        """No mast moves and every set-point rests on its target, where the mast is."""
        return bool(
            not self.qd.any()
            and not self.sp_vel.any()
            and np.array_equal(self.sp_pos, self.sp_target)
            and np.array_equal(self.q, self.sp_pos)
        )

    def _compiled_events(self, cmd: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> BatchEvents:
        """The events of a step the compiled loop ran (its commands ``cmd`` now the last)."""
        self.prev_cmd = cmd.copy()
        self.compiled_steps += 1
        return BatchEvents(
            slack=lo <= 0.0,
            overload=hi > self.t_max,
            tension_min_n=lo,
            tension_max_n=hi,
            finite=np.isfinite(self.p).all(axis=1) & np.isfinite(self.v).all(axis=1),
        )

    def _setpoint_step(self) -> None:
        """One substep of the mast set-points (:func:`~ucpr_gym.laws.setpoint_step`; its
        compiled copy, bit for bit the same, on the numba backend)."""
        if self.backend == "numba":
            kernel.setpoint_steps(
                self.sp_pos, self.sp_vel, self.sp_target, self.sp_rate, self.sp_accel, self.dt, 1
            )
            return
        self.sp_pos, self.sp_vel = setpoint_step(
            self.sp_pos, self.sp_vel, self.sp_target, self.sp_rate, self.sp_accel, self.dt
        )

    def _move_masts(self, pulley_m: np.ndarray, d: np.ndarray, k: np.ndarray) -> None:
        """Mast joints: external forces, Bullet's joint-motor impulse, position update."""
        qd = self.motors.act(self.q, self.qd, self.sp_pos, self.sp_vel, pulley_m, d, k)
        if np.array_equal(qd, self.qd) and not qd.any():
            return
        self.qd = qd
        self.q = self.q + self.dt * qd
        self.geometry.valid = False
        self._static = False

    def _step_compiled(self, cmd, n, interpolate, hold_bound, lo, hi) -> BatchEvents | None:
        """All substeps in the compiled loop; None (state untouched) if a motor might reach
        its force limit, so that the numpy path runs the step instead."""
        geo = self._pulleys()
        saved = (self.p.copy(), self.v.copy(), self.l0.copy(), self.wrate.copy())
        ok = kernel.run_static_substeps(
            geo.minus_offset_m,
            self.p,
            self.v,
            self.l0,
            self.wrate,
            self.prev_cmd,
            cmd,
            n,
            interpolate,
            self.ea,
            self.damp,
            self.dt_inv_m,
            self.gravity_dt,
            self.w_rate,
            self.w_accel,
            self.w_lag,
            self.dt,
            hold_bound,
            lo,
            hi,
            self._d,
            self._k,
        )
        if not ok:
            self.p, self.v, self.l0, self.wrate = saved
            lo.fill(np.inf)
            hi.fill(-np.inf)
            return None
        self.motors.hold()
        return self._compiled_events(cmd, lo, hi)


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

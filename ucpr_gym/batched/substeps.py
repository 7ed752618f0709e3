"""Substep integration of the batched physics (semi-implicit Euler, as PyBullet): pulley
geometry, cable law, end-effector, winches and mast set-points; numpy or the compiled loop."""

from __future__ import annotations

import numpy as np

from ucpr_gym.batched import kernel
from ucpr_gym.batched.state import BatchEvents
from ucpr_gym.laws import cable_tension_n, setpoint_step, winch_step

__all__ = ["Substeps"]


class Substeps:
    """Stepping of :class:`ucpr_gym.batched.physics.BatchedUcpr`."""

    def _update_geometry(self) -> None:
        q, qd = self.q, self.qd
        ang = self.theta0 + q[:, :3]
        ax, ay = self.radius * np.cos(ang), self.radius * np.sin(ang)
        az = self.height0 + q[:, 3:]
        pulley = self._pulley
        pulley[:, :, 0], pulley[:, :, 1], pulley[:, :, 2] = ax, ay, az
        np.subtract(pulley, self.offset, out=self._aoff)
        w = qd[:, :3]
        adot = self._adot
        adot[:, :, 0], adot[:, :, 1], adot[:, :, 2] = -ay * w, ax * w, qd[:, 3:]
        self._geometry_valid = True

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
        if self._hold_bound is None:
            # Tension above which a motor could reach its force limit while holding a mast.
            self._hold_bound = min(
                float(np.min(self.imax[:, :3] / (dt * self.radius))),
                float(np.min(self.imax[:, 3:] / dt - self.m6[:, 3:] * self.g6[:, 3:])),
            )
        hold_bound = self._hold_bound
        d, k = self._d, self._k
        if self.backend == "numba" and self._static and self._exact_hold:
            events = self._step_compiled(cmd, n, interpolate, hold_bound, lo, hi)
            if events is not None:
                return events
        f = np.empty((self.num_envs, 3))
        for s in range(n):
            c = prev + ((s + 1) / n) * diff if interpolate else cmd
            if not self._geometry_valid:
                self._update_geometry()
            np.subtract(self._aoff, self.p[:, None, :], out=d)
            length = np.sqrt(np.einsum("nij,nij->ni", d, d))
            if self._static:
                rate = np.einsum("nij,nj->ni", d, self.v)
                np.negative(rate, out=rate)
            else:
                rate = np.einsum("nij,nij->ni", d, self._adot - self.v[:, None, :])
            rate /= length
            t = cable_tension_n(length, self.l0, rate, self.ea, self.damp)
            np.minimum(lo, t, out=lo)
            np.maximum(hi, t, out=hi)
            np.divide(t, length, out=k)
            np.einsum("ni,nij->nj", k, d, out=f)
            if not self._static or not self._exact_hold or t.max() >= hold_bound:
                self._mast_dynamics(d, k)
            else:
                self._efforts_valid = False
            f *= self.dt_inv_m
            f -= self.gravity_dt
            self.v += f
            self.p += self.v * dt
            self.l0, self.wrate = winch_step(
                self.l0, self.wrate, c, self.w_rate, self.w_accel, self.w_lag, dt
            )
            if not self._static:
                self.sp_pos, self.sp_vel = setpoint_step(
                    self.sp_pos, self.sp_vel, self.sp_target, self.sp_rate, self.sp_accel, dt
                )
                self._static = bool(
                    not self.qd.any()
                    and not self.sp_vel.any()
                    and np.array_equal(self.sp_pos, self.sp_target)
                    and np.array_equal(self.q, self.sp_pos)
                )
        self.prev_cmd = cmd.copy()
        return BatchEvents(
            slack=lo <= 0.0,
            overload=hi > self.t_max,
            tension_min_n=lo,
            tension_max_n=hi,
            finite=np.isfinite(f).all(axis=1),
        )

    def _step_compiled(self, cmd, n, interpolate, hold_bound, lo, hi) -> BatchEvents | None:
        """All substeps in the compiled loop; None (state untouched) if a motor might reach
        its force limit, so that the numpy path runs the step instead."""
        if not self._geometry_valid:
            self._update_geometry()
        saved = (self.p.copy(), self.v.copy(), self.l0.copy(), self.wrate.copy())
        ok = kernel.run_static_substeps(
            self._aoff,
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
        self._efforts_valid = False
        self.prev_cmd = cmd.copy()
        self.compiled_steps += 1
        return BatchEvents(
            slack=lo <= 0.0,
            overload=hi > self.t_max,
            tension_min_n=lo,
            tension_max_n=hi,
            finite=np.isfinite(self.p).all(axis=1) & np.isfinite(self.v).all(axis=1),
        )

"""Actuator models in plain Python floats (called once per physics substep).

- :class:`WinchBank`: each cable's rest length L0 is the drum position of a velocity-servoed
  winch. The drum velocity command is ``(c − L0)/τ`` (a first-order lag of time constant τ
  towards the command c), clipped to ±rate_max, and the drum velocity changes by at most
  accel_max·dt per step. Away from the limits L0 is exactly a first-order lag of c, so a
  feedforward ``c = L0_des + τ·dL0_des/dt`` cancels it (docs/physics.md §6).
- :class:`SetpointBank`: rate- and acceleration-limited set-points for the mast joints. A
  set-point moves towards its target and brakes in time to stop on it
  (``v = sign(e)·min(rate_max, sqrt(2·a_max·|e|))``), so it never overshoots.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = ["SetpointBank", "WinchBank"]


class WinchBank:
    """Three winches: rest lengths ``l0_m``, drum velocities ``v_m_s`` (lists of 3 floats)."""

    __slots__ = ("_accel_dt", "_dt", "_gain", "_vmax", "l0_m", "v_m_s")

    def __init__(self, rate_max_m_s: float, accel_max_m_s2: float, lag_s: float, dt_s: float):
        self._dt = float(dt_s)
        self._vmax = float(rate_max_m_s)
        self._accel_dt = float(accel_max_m_s2) * self._dt
        # τ = 0: the drum tries to reach the command in one step (still rate/accel-limited).
        self._gain = 1.0 / max(float(lag_s), self._dt)
        self.l0_m = [0.0, 0.0, 0.0]
        self.v_m_s = [0.0, 0.0, 0.0]

    def reset(self, l0_m: Sequence[float]) -> None:
        """At rest at the given rest lengths."""
        self.l0_m = [float(v) for v in l0_m]
        self.v_m_s = [0.0, 0.0, 0.0]

    def constants(self) -> tuple[float, float, float, float]:
        """``(1/τ, rate_max, accel_max·dt, dt)``: what :meth:`advance` computes with (for
        the substep loop's unrolled copy of it)."""
        return self._gain, self._vmax, self._accel_dt, self._dt

    def advance(self, c0: float, c1: float, c2: float) -> list[float]:
        """One step towards the commands; returns the new rest lengths (the same list)."""
        l0, v = self.l0_m, self.v_m_s
        gain, vmax, adt, dt = self._gain, self._vmax, self._accel_dt, self._dt
        for i, c in ((0, c0), (1, c1), (2, c2)):
            vd = (c - l0[i]) * gain
            if vd > vmax:
                vd = vmax
            elif vd < -vmax:
                vd = -vmax
            dv = vd - v[i]
            if dv > adt:
                dv = adt
            elif dv < -adt:
                dv = -adt
            v[i] += dv
            l0[i] += v[i] * dt
        return l0

    def get_state(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        return tuple(self.l0_m), tuple(self.v_m_s)

    def set_state(self, state: tuple[tuple[float, ...], tuple[float, ...]]) -> None:
        self.l0_m, self.v_m_s = list(state[0]), list(state[1])


class SetpointBank:
    """Rate/acceleration-limited set-points following targets without overshoot."""

    __slots__ = ("_amax", "_dt", "_vmax", "moving", "pos", "target", "vel")

    def __init__(self, rate_max: Sequence[float], accel_max: Sequence[float], dt_s: float):
        self._vmax = [float(v) for v in rate_max]
        self._amax = [float(v) for v in accel_max]
        self._dt = float(dt_s)
        n = len(self._vmax)
        self.pos = [0.0] * n
        self.vel = [0.0] * n
        self.target = [0.0] * n
        self.moving = False

    def reset(self, pos: Sequence[float]) -> None:
        """At rest at ``pos`` with the targets there."""
        self.pos = [float(v) for v in pos]
        self.vel = [0.0] * len(self.pos)
        self.target = list(self.pos)
        self.moving = False

    def set_target(self, target: Sequence[float]) -> None:
        self.target = [float(v) for v in target]
        self.moving = self.moving or self.target != self.pos

    def advance(self) -> bool:
        """One step; returns True if any set-point moved (the motors need new targets)."""
        if not self.moving:
            return False
        dt = self._dt
        still = True
        for i, tgt in enumerate(self.target):
            p, v, a = self.pos[i], self.vel[i], self._amax[i]
            e = tgt - p
            if e == 0.0 and v == 0.0:
                continue
            # Velocity that still lets the set-point stop on the target (after this step).
            vd = math.copysign(min(self._vmax[i], math.sqrt(2.0 * a * abs(e))), e)
            dv = max(-a * dt, min(a * dt, vd - v))
            v += dv
            step = v * dt
            if (
                (e > 0 and step >= e)
                or (e < 0 and step <= e)
                or (abs(e) < 1e-12 and abs(v) <= a * dt)
            ):
                p, v = tgt, 0.0  # arrive exactly
            else:
                p += step
                still = False
            self.pos[i], self.vel[i] = p, v
        self.moving = not still
        return True

    def get_state(self) -> tuple:
        return tuple(self.pos), tuple(self.vel), tuple(self.target), self.moving

    def set_state(self, state: tuple) -> None:
        self.pos, self.vel, self.target = list(state[0]), list(state[1]), list(state[2])
        self.moving = state[3]

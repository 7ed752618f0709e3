"""A compiled substep loop for the common case: every mast at rest and held (optional numba).

While no mast moves and every mast motor holds (``k_d = 1``, cable loads below the force
limits), the pulleys stay put and one substep of every robot is the cable law, the
end-effector's semi-implicit Euler step and the winch law. :func:`run_static_substeps` runs
all substeps of all robots in one compiled loop (robots outer, substeps inner, the three
cables unrolled), ~10-20× faster than the numpy substep of :class:`BatchedUcpr`.

It copies two laws of :mod:`ucpr_gym.laws` (the cable law and the winch law) in plain
floats; ``tests/batched/test_vector_physics.py`` checks it equals the numpy path, which calls
those laws, to 1e-12 on random states with slack cables and rate/acceleration-limited winches.
:func:`setpoint_steps` copies the mast set-point law (:func:`~ucpr_gym.laws.setpoint_step`,
the same operations in the same order, for the steps where the masts move; tested equal bit for
bit). Without numba (``pip install numba``, the ``fast`` extra) :data:`AVAILABLE` is False and the
numpy path runs.
"""

from __future__ import annotations

import math

import numpy as np

from ucpr_gym.laws.setpoints import ARRIVE_TOLERANCE

try:
    import numba
except ImportError:  # pragma: no cover - exercised where numba is absent
    numba = None

__all__ = [
    "AVAILABLE",
    "run_moving_substeps",
    "run_static_substeps",
    "setpoint_steps",
    "step_moving",
]

AVAILABLE = numba is not None


def _run_static_substeps(
    aoff,
    p,
    v,
    l0,
    wrate,
    prev_cmd,
    cmd,
    n_sub,
    interpolate,
    ea,
    damp,
    dt_inv_m,
    gravity_dt,
    w_rate,
    w_accel,
    w_lag,
    dt,
    hold_bound,
    lo,
    hi,
    d_last,
    k_last,
):
    """All substeps of all robots with the masts held; arrays are updated in place.

    Returns False (the state is then partly advanced: the caller restores it) as soon as a
    tension reaches ``hold_bound``, where a mast motor might reach its force limit.
    """
    n = p.shape[0]
    for i in range(n):
        x, y, z = p[i, 0], p[i, 1], p[i, 2]
        vx, vy, vz = v[i, 0], v[i, 1], v[i, 2]
        e, c = ea[i, 0], damp[i, 0]
        vmax, adt = w_rate[i, 0], w_accel[i, 0] * dt
        gain = 1.0 / max(w_lag[i, 0], dt)
        mx, my, mz = dt_inv_m[i, 0], dt_inv_m[i, 1], dt_inv_m[i, 2]
        for s in range(n_sub):
            frac = (s + 1) / n_sub
            fx = fy = fz = 0.0
            for j in range(3):
                dx = aoff[i, j, 0] - x
                dy = aoff[i, j, 1] - y
                dz = aoff[i, j, 2] - z
                length = math.sqrt(dx * dx + dy * dy + dz * dz)
                rate = -(dx * vx + dy * vy + dz * vz) / length
                r = l0[i, j]
                t = 0.0
                if length > r:
                    t = max(e * (length - r) / r + c * rate, 0.0)
                if t >= hold_bound:
                    return False
                if t < lo[i, j]:
                    lo[i, j] = t
                if t > hi[i, j]:
                    hi[i, j] = t
                k = t / length
                fx += k * dx
                fy += k * dy
                fz += k * dz
                if s == n_sub - 1:
                    d_last[i, j, 0], d_last[i, j, 1], d_last[i, j, 2] = dx, dy, dz
                    k_last[i, j] = k
            vx += fx * mx - gravity_dt[i, 0]
            vy += fy * my - gravity_dt[i, 1]
            vz += fz * mz - gravity_dt[i, 2]
            x += vx * dt
            y += vy * dt
            z += vz * dt
            for j in range(3):  # the winch law
                target = (
                    prev_cmd[i, j] + frac * (cmd[i, j] - prev_cmd[i, j])
                    if interpolate
                    else cmd[i, j]
                )
                vd = min(max((target - l0[i, j]) * gain, -vmax), vmax)
                w = wrate[i, j]
                w = w + min(max(vd - w, -adt), adt)
                wrate[i, j] = w
                l0[i, j] = l0[i, j] + w * dt
        p[i, 0], p[i, 1], p[i, 2] = x, y, z
        v[i, 0], v[i, 1], v[i, 2] = vx, vy, vz
    return True


run_static_substeps = (
    numba.njit(cache=True, nogil=True)(_run_static_substeps) if AVAILABLE else _run_static_substeps
)


def _setpoint_one(p, v0, tgt, rate, a, dt):  # noqa: ANN001, ANN202
    """One step of one set-point not at rest (``setpoint_step``'s operations)."""
    e = tgt - p
    adt = a * dt
    vd = math.copysign(min(rate, math.sqrt(2.0 * a * abs(e))), e)
    v = v0 + max(-adt, min(adt, vd - v0))
    step = v * dt
    if (
        (e > 0 and step >= e)
        or (e < 0 and step <= e)
        or (abs(e) < ARRIVE_TOLERANCE and abs(v) <= adt)
    ):
        return tgt, 0.0
    return p + step, v


def _setpoint_steps(pos, vel, target, rate_max, accel_max, dt, n_steps):  # noqa: ANN001, ANN202
    for i in range(pos.shape[0]):
        for j in range(pos.shape[1]):
            p, v0, tgt = pos[i, j], vel[i, j], target[i, j]
            a, rate = accel_max[i, j], rate_max[i, j]
            for _ in range(n_steps):
                if tgt - p == 0.0 and v0 == 0.0:
                    break  # at rest on its target: no later step changes it
                p, v0 = _setpoint_one(p, v0, tgt, rate, a, dt)
            pos[i, j], vel[i, j] = p, v0


if AVAILABLE:
    _setpoint_one = numba.njit(cache=True, nogil=True, inline="always")(_setpoint_one)

_setpoint_steps_compiled = (
    numba.njit(cache=True, nogil=True)(_setpoint_steps) if AVAILABLE else _setpoint_steps
)


def setpoint_steps(pos, vel, target, rate_max, accel_max, dt_s: float, n_steps: int) -> None:  # noqa: ANN001
    """``n_steps`` steps of :func:`~ucpr_gym.laws.setpoint_step` on the set-points ``pos``,
    ``vel`` (N, M, changed in place) towards ``target`` with the limits ``rate_max``,
    ``accel_max`` (all (N, M) float arrays, C-contiguous), compiled if :data:`AVAILABLE`."""
    _setpoint_steps_compiled(pos, vel, target, rate_max, accel_max, float(dt_s), int(n_steps))


def _run_moving_substeps(
    geo,
    p,
    v,
    q,
    qd,
    l0,
    wrate,
    sp,
    prev_cmd,
    cmd,
    n_sub,
    interpolate,
    cable,
    dt_inv_m,
    gravity_dt,
    winch,
    motor,
    kp,
    kd,
    dt,
    lo,
    hi,
    d_last,
    k_last,
    impulse,
):
    """All substeps of all robots with the masts moving, arrays updated in place: the numpy
    path of ``BatchedUcpr.step`` (pulleys, cable law, joint motors, semi-implicit Euler,
    winch law, set-point law) one robot at a time.

    ``geo`` (N, 3, 6): per cable R, θ0, H0 and r_B (xyz); ``sp`` (N, 6, 3): set-point
    position, velocity, target; ``cable`` (N, 2): EA, damping; ``winch`` (N, 3): rate and
    acceleration limits, lag; ``motor`` (N, 6, 6): joint mass, 1/mass, gravity, impulse
    limit, set-point rate and acceleration limits.
    """
    n = p.shape[0]
    pax = np.empty(3)
    pay = np.empty(3)
    dd = np.empty((3, 3))
    kk = np.empty(3)
    for i in range(n):
        e, c = cable[i, 0], cable[i, 1]
        vmax, adt_w = winch[i, 0], winch[i, 1] * dt
        gain = 1.0 / max(winch[i, 2], dt)
        for s in range(n_sub):
            frac = (s + 1) / n_sub
            fx = fy = fz = 0.0
            for j in range(3):
                ang = geo[i, j, 1] + q[i, j]
                ax = geo[i, j, 0] * math.cos(ang)
                ay = geo[i, j, 0] * math.sin(ang)
                az = geo[i, j, 2] + q[i, 3 + j]
                pax[j], pay[j] = ax, ay
                w = qd[i, j]
                dx = (ax - geo[i, j, 3]) - p[i, 0]
                dy = (ay - geo[i, j, 4]) - p[i, 1]
                dz = (az - geo[i, j, 5]) - p[i, 2]
                length = math.sqrt(dx * dx + dy * dy + dz * dz)
                rate = dx * (-ay * w - v[i, 0]) + dy * (ax * w - v[i, 1])
                rate = (rate + dz * (qd[i, 3 + j] - v[i, 2])) / length
                rest = l0[i, j]
                t = 0.0
                if length > rest:
                    t = max(e * (length - rest) / rest + c * rate, 0.0)
                lo[i, j] = min(lo[i, j], t)
                hi[i, j] = max(hi[i, j], t)
                k = t / length
                kk[j] = k
                dd[j, 0], dd[j, 1], dd[j, 2] = dx, dy, dz
                fx += k * dx
                fy += k * dy
                fz += k * dz
            for m in range(6):  # the joint motors: cable effort, impulse, new rate
                j = m % 3
                if m < 3:
                    force = -kk[j] * (pax[j] * dd[j, 1] - pay[j] * dd[j, 0])
                else:
                    force = -kk[j] * dd[j, 2]
                mass, inv, imax = motor[i, m, 0], motor[i, m, 1], motor[i, m, 3]
                qd1 = qd[i, m] + dt * (force * inv - motor[i, m, 2])
                target = kp * (sp[i, m, 0] - q[i, m]) / dt + qd1 + kd * (sp[i, m, 1] - qd1)
                imp = min(max((target - qd1) * mass, -imax), imax)
                impulse[i, m] = imp
                qd[i, m] = target if abs(imp) < imax else qd1 + imp * inv
            for m in range(6):
                q[i, m] = q[i, m] + dt * qd[i, m]
            v[i, 0] += fx * dt_inv_m[i, 0] - gravity_dt[i, 0]
            v[i, 1] += fy * dt_inv_m[i, 1] - gravity_dt[i, 1]
            v[i, 2] += fz * dt_inv_m[i, 2] - gravity_dt[i, 2]
            p[i, 0] += v[i, 0] * dt
            p[i, 1] += v[i, 1] * dt
            p[i, 2] += v[i, 2] * dt
            for j in range(3):
                if interpolate:
                    target = prev_cmd[i, j] + frac * (cmd[i, j] - prev_cmd[i, j])
                else:
                    target = cmd[i, j]
                vd = min(max((target - l0[i, j]) * gain, -vmax), vmax)
                w = wrate[i, j]
                w = w + min(max(vd - w, -adt_w), adt_w)
                wrate[i, j] = w
                l0[i, j] = l0[i, j] + w * dt
            for m in range(6):  # the set-point law, one step
                pos, vel, tgt = sp[i, m, 0], sp[i, m, 1], sp[i, m, 2]
                if tgt - pos != 0.0 or vel != 0.0:
                    sp[i, m, 0], sp[i, m, 1] = _setpoint_one(
                        pos, vel, tgt, motor[i, m, 4], motor[i, m, 5], dt
                    )
        for j in range(3):
            k_last[i, j] = kk[j]
            d_last[i, j, 0], d_last[i, j, 1], d_last[i, j, 2] = dd[j, 0], dd[j, 1], dd[j, 2]


run_moving_substeps = (
    numba.njit(cache=True, nogil=True)(_run_moving_substeps) if AVAILABLE else _run_moving_substeps
)


def step_moving(ph, cmd, n_sub: int, interpolate: bool, lo, hi) -> None:  # noqa: ANN001
    """:func:`run_moving_substeps` on the arrays of ``ph`` (a ``BatchedUcpr``), which it
    updates: state, set-points, the motors' impulse (valid) and the last substep's cable
    vectors; the pulley geometry is left to recompute."""
    geo, mot, num = ph.geometry, ph.motors, ph.num_envs
    table = np.empty((num, 3, 6))
    table[..., 0], table[..., 1], table[..., 2] = geo.radius_m, geo.angle0_rad, geo.height0_m
    table[..., 3:] = geo.offset_m
    sp = np.stack([ph.sp_pos, ph.sp_vel, ph.sp_target], axis=-1)
    motor = np.stack(
        [mot.mass, mot.inv_mass, mot.gravity, mot.impulse_max, ph.sp_rate, ph.sp_accel],
        axis=-1,
    )
    ph.p, ph.v = np.ascontiguousarray(ph.p), np.ascontiguousarray(ph.v)
    ph.q, ph.qd = ph.q.copy(), ph.qd.copy()
    ph.l0, ph.wrate = ph.l0.copy(), ph.wrate.copy()
    impulse = np.empty((num, 6))
    run_moving_substeps(
        table,
        ph.p,
        ph.v,
        ph.q,
        ph.qd,
        ph.l0,
        ph.wrate,
        sp,
        np.ascontiguousarray(ph.prev_cmd),
        cmd,
        n_sub,
        interpolate,
        np.concatenate([ph.ea, ph.damp], axis=1),
        ph.dt_inv_m,
        ph.gravity_dt,
        np.concatenate([ph.w_rate, ph.w_accel, ph.w_lag], axis=1),
        motor,
        float(mot.kp),
        float(mot.kd),
        ph.dt,
        lo,
        hi,
        ph._d,
        ph._k,
        impulse,
    )
    ph.sp_pos, ph.sp_vel = sp[..., 0].copy(), sp[..., 1].copy()
    mot.impulse, mot.impulse_valid = impulse, True
    ph.geometry.valid = False

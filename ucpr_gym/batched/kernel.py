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

from ucpr_gym.laws.setpoints import ARRIVE_TOLERANCE

try:
    import numba
except ImportError:  # pragma: no cover - exercised where numba is absent
    numba = None

__all__ = ["AVAILABLE", "run_static_substeps", "setpoint_steps"]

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


def _setpoint_steps(pos, vel, target, rate_max, accel_max, dt, n_steps):  # noqa: ANN001, ANN202
    for i in range(pos.shape[0]):
        for j in range(pos.shape[1]):
            p, v0, tgt = pos[i, j], vel[i, j], target[i, j]
            a, rate = accel_max[i, j], rate_max[i, j]
            adt = a * dt
            for _ in range(n_steps):
                e = tgt - p
                if e == 0.0 and v0 == 0.0:
                    break  # at rest on its target: no later step changes it
                vd = math.copysign(min(rate, math.sqrt(2.0 * a * abs(e))), e)
                v = v0 + max(-adt, min(adt, vd - v0))
                step = v * dt
                if (
                    (e > 0 and step >= e)
                    or (e < 0 and step <= e)
                    or (abs(e) < ARRIVE_TOLERANCE and abs(v) <= adt)
                ):
                    p, v0 = tgt, 0.0
                else:
                    p, v0 = p + step, v
            pos[i, j], vel[i, j] = p, v0


_setpoint_steps_compiled = (
    numba.njit(cache=True, nogil=True)(_setpoint_steps) if AVAILABLE else _setpoint_steps
)


def setpoint_steps(pos, vel, target, rate_max, accel_max, dt_s: float, n_steps: int) -> None:  # noqa: ANN001
    """``n_steps`` steps of :func:`~ucpr_gym.laws.setpoint_step` on the set-points ``pos``,
    ``vel`` (N, M, changed in place) towards ``target`` with the limits ``rate_max``,
    ``accel_max`` (all (N, M) float arrays, C-contiguous), compiled if :data:`AVAILABLE`."""
    _setpoint_steps_compiled(pos, vel, target, rate_max, accel_max, float(dt_s), int(n_steps))

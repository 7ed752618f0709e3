"""The physics substep loop (the hot path: plain floats, three cables unrolled).

Per substep: one ``getJointStates`` (P, Ṗ and the six mast joints), the cable law
``T = max(0, EA/L0·(L − L0) + c·dL/dt)`` while taut and 0 while slack, one
``setJointMotorControlArray(TORQUE_CONTROL)`` carrying the summed cable force on the three
end-effector joints and the equal and opposite pulley forces as mast joint efforts
(``τ_θ = (A × F)_z`` about the base axis, ``f_H = F_z``), ``stepSimulation``, then the winch and
mast set-point updates. Joint motors persist under TORQUE_CONTROL in PyBullet, so the masts stay
position-controlled while the cable reaction is added to their joints.
"""

from __future__ import annotations

import math

from ucpr_gym.sim._pybullet import pybullet
from ucpr_gym.sim.cables import Cables
from ucpr_gym.sim.joints import NJ
from ucpr_gym.sim.multibody import RobotBody

__all__ = ["run_substeps"]


def run_substeps(
    body: RobotBody, cables: Cables, cmds: list
) -> tuple[list[float], list[float], bool]:
    """Run one substep of ``body`` and ``cables`` per winch command triple in ``cmds``.

    The cable law here is an unrolled copy of :func:`ucpr_gym.laws.cable.cable_tension_n`
    and the winch update one of :meth:`~ucpr_gym.sim.actuators.WinchBank.advance` on local
    floats (both tested equal, the winch bit for bit); the set-points advance with
    ``cables.mast``.

    Returns:
        Per cable minimum and maximum tension over the substeps, and whether the last
        forces were finite.
    """
    get_states, set_motors, step_sim = body.read_joints, body.set_motors, body.step
    bid, cid, joints = body.body_id, body.client_id, list(range(NJ))
    torque_mode = pybullet.TORQUE_CONTROL
    R = cables.base_radius_m
    ea, damp = cables.stiffness_ea_n, cables.damping_n_s_m
    (
        (th0, h0, ox0, oy0, oz0, _, _),
        (th1, h1, ox1, oy1, oz1, _, _),
        (th2, h2, ox2, oy2, oz2, _, _),
    ) = cables.anchors
    winch, mast = cables.winch, cables.mast
    r0, r1, r2 = winch.l0_m
    v0, v1, v2 = winch.v_m_s
    gain, vmax, adt, wdt = winch.constants()
    send = body.send_mast_targets
    cos, sin, sqrt = math.cos, math.sin, math.sqrt
    inf = math.inf
    lo0 = lo1 = lo2 = inf
    hi0 = hi1 = hi2 = -inf
    fx = 0.0
    for c0, c1, c2 in cmds:
        (
            (x, vx, _, _),
            (y, vy, _, _),
            (z, vz, _, _),
            (a0, w0, _, _),
            (e0, u0, _, _),
            (a1, w1, _, _),
            (e1, u1, _, _),
            (a2, w2, _, _),
            (e2, u2, _, _),
        ) = get_states()
        # cable 0
        a = th0 + a0
        ax, ay = R * cos(a), R * sin(a)
        dx, dy, dz = ax - x - ox0, ay - y - oy0, h0 + e0 - z - oz0
        L = sqrt(dx * dx + dy * dy + dz * dz)
        r = r0
        t = (
            ea * (L - r) / r
            + damp * (dx * (-ay * w0 - vx) + dy * (ax * w0 - vy) + dz * (u0 - vz)) / L
            if L > r
            else 0.0
        )
        if t < 0.0:
            t = 0.0
        if t < lo0:
            lo0 = t
        if t > hi0:
            hi0 = t
        k = t / L
        fx, fy, fz = k * dx, k * dy, k * dz
        q0, p0 = -k * (ax * dy - ay * dx), -fz
        # cable 1
        a = th1 + a1
        ax, ay = R * cos(a), R * sin(a)
        dx, dy, dz = ax - x - ox1, ay - y - oy1, h1 + e1 - z - oz1
        L = sqrt(dx * dx + dy * dy + dz * dz)
        r = r1
        t = (
            ea * (L - r) / r
            + damp * (dx * (-ay * w1 - vx) + dy * (ax * w1 - vy) + dz * (u1 - vz)) / L
            if L > r
            else 0.0
        )
        if t < 0.0:
            t = 0.0
        if t < lo1:
            lo1 = t
        if t > hi1:
            hi1 = t
        k = t / L
        fx, fy = fx + k * dx, fy + k * dy
        q1, p1 = -k * (ax * dy - ay * dx), -k * dz
        fz -= p1
        # cable 2
        a = th2 + a2
        ax, ay = R * cos(a), R * sin(a)
        dx, dy, dz = ax - x - ox2, ay - y - oy2, h2 + e2 - z - oz2
        L = sqrt(dx * dx + dy * dy + dz * dz)
        r = r2
        t = (
            ea * (L - r) / r
            + damp * (dx * (-ay * w2 - vx) + dy * (ax * w2 - vy) + dz * (u2 - vz)) / L
            if L > r
            else 0.0
        )
        if t < 0.0:
            t = 0.0
        if t < lo2:
            lo2 = t
        if t > hi2:
            hi2 = t
        k = t / L
        fx, fy = fx + k * dx, fy + k * dy
        q2, p2 = -k * (ax * dy - ay * dx), -k * dz
        fz -= p2
        set_motors(
            bid,
            joints,
            torque_mode,
            forces=(fx, fy, fz, q0, p0, q1, p1, q2, p2),
            physicsClientId=cid,
        )
        step_sim(physicsClientId=cid)
        # winch update (WinchBank.advance), cable 0, 1, 2
        vd = (c0 - r0) * gain
        vd = vmax if vd > vmax else -vmax if vd < -vmax else vd
        dv = vd - v0
        v0 += adt if dv > adt else -adt if dv < -adt else dv
        r0 += v0 * wdt
        vd = (c1 - r1) * gain
        vd = vmax if vd > vmax else -vmax if vd < -vmax else vd
        dv = vd - v1
        v1 += adt if dv > adt else -adt if dv < -adt else dv
        r1 += v1 * wdt
        vd = (c2 - r2) * gain
        vd = vmax if vd > vmax else -vmax if vd < -vmax else vd
        dv = vd - v2
        v2 += adt if dv > adt else -adt if dv < -adt else dv
        r2 += v2 * wdt
        if mast.moving and mast.advance():
            send(cables)
    winch.l0_m[:] = (r0, r1, r2)
    winch.v_m_s[:] = (v0, v1, v2)
    return [lo0, lo1, lo2], [hi0, hi1, hi2], math.isfinite(fx)

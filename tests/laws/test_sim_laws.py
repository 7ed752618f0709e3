"""The simulator's unrolled per-substep copies of the laws equal the vectorised laws of
``ucpr_gym.laws`` on random states (taut and slack cables, moving masts)."""

from __future__ import annotations

import numpy as np
import pytest

from ucpr_gym.laws import (
    MastLimits,
    cable_length_rate_m_s,
    cable_tension_n,
    setpoint_step,
    winch_step,
)
from ucpr_gym.model.kinematics import attachment_offsets
from ucpr_gym.params import default_robot
from ucpr_gym.settings import SimParams
from ucpr_gym.sim import UcprSim
from ucpr_gym.sim.actuators import SetpointBank, WinchBank
from ucpr_gym.sim.joints import EE_JOINTS, MAST_ANGLE_JOINTS, MAST_HEIGHT_JOINTS


def _law_tensions(sim: UcprSim) -> np.ndarray:
    """The cable law on the state PyBullet holds now, from the joint states alone."""
    robot, st = sim.robot, sim.state()
    a = np.array(robot.mast_angles_rad) + st.mast_angle_rad
    r = robot.base_radius_m
    pulley = np.stack([r * np.cos(a), r * np.sin(a), robot.mast_heights_m + st.mast_height_m], -1)
    pulley_v = np.stack(
        [
            -r * np.sin(a) * st.mast_angle_rate_rad_s,
            r * np.cos(a) * st.mast_angle_rate_rad_s,
            st.mast_height_rate_m_s,
        ],
        -1,
    )
    d = pulley - (st.p_m + attachment_offsets(robot))
    # Tension amplifies a length error by EA/L0 (2e5 N/m): the law takes the simulator's L
    # (checked against the geometry here to 1e-12 m) so that 1e-12 N compares the law alone.
    np.testing.assert_allclose(st.cable_length_m, np.linalg.norm(d, axis=-1), rtol=0, atol=1e-12)
    rate = cable_length_rate_m_s(d, pulley_v, st.v_m_s)
    cable = robot.cable
    return cable_tension_n(
        st.cable_length_m,
        st.rest_length_m,
        rate,
        cable.stiffness_ea_n,
        cable.damping_n_s_m,
    )


def test_substep_loop_and_state_apply_the_cable_law_on_random_states():
    rng = np.random.default_rng(7)
    slack = pushing = taut = 0
    with UcprSim() as sim:
        c, body = sim.client, sim.body_id
        for _ in range(60):
            ang = rng.uniform(-0.3, 0.3, 3)
            hgt = rng.uniform(-0.1, 0.1, 3)
            sim.reset((*rng.uniform(-0.05, 0.05, 2), rng.uniform(0.25, 0.32)), ang, hgt)
            # perturb around the equilibrium by ~ the cable stretch, with random velocities,
            # so some cables are slack and some taut, and the masts move
            p = sim.state().p_m + rng.uniform(-3e-4, 3e-4, 3)
            for j, x in zip(EE_JOINTS, p, strict=True):
                c.resetJointState(body, j, x, rng.uniform(-0.2, 0.2))
            for j, x in zip(MAST_ANGLE_JOINTS, ang, strict=True):
                c.resetJointState(body, j, x, rng.uniform(-0.5, 0.5))
            for j, x in zip(MAST_HEIGHT_JOINTS, hgt, strict=True):
                c.resetJointState(body, j, x, rng.uniform(-0.05, 0.05))
            law = _law_tensions(sim)
            length, rest = sim.state().cable_length_m, sim.state().rest_length_m
            np.testing.assert_allclose(sim.state().tension_n, law, rtol=1e-12, atol=1e-12)
            # one substep: the loop's tension extremes are the tensions it applied
            ev = sim.step(sim.state().rest_length_m, n_substeps=1)
            np.testing.assert_allclose(ev.tension_min_n, law, rtol=1e-12, atol=1e-12)
            np.testing.assert_array_equal(ev.tension_min_n == 0.0, law == 0.0)
            slack += int(np.sum(length <= rest))
            pushing += int(np.sum((length > rest) & (law == 0.0)))  # the damper would push
            taut += int(np.sum(law > 0.0))
    assert slack >= 5 and pushing >= 2 and taut >= 10  # every branch exercised


@pytest.mark.parametrize("lag_s", [0.02, 0.0])
def test_winch_bank_equals_winch_step_on_random_commands(lag_s):
    rng = np.random.default_rng(3)
    robot, dt = default_robot(), 1e-3
    w = robot.winch
    bank = WinchBank(w.rate_max_m_s, w.accel_max_m_s2, lag_s, dt)
    l0 = rng.uniform(0.4, 0.6, 3)
    bank.reset(l0.tolist())
    v = np.zeros(3)
    for k in range(3000):
        # long holds (rate/accel limits and the lag) and random jumps, small and big
        if k % 97 == 0:
            cmd = l0 + rng.choice([1e-5, 1e-3, 0.2]) * rng.standard_normal(3)
        bank.advance(*cmd.tolist())
        l0, v = winch_step(l0, v, cmd, w.rate_max_m_s, w.accel_max_m_s2, lag_s, dt)
        np.testing.assert_allclose(bank.l0_m, l0, rtol=0, atol=1e-12)
        np.testing.assert_allclose(bank.v_m_s, v, rtol=0, atol=1e-12)


def test_setpoint_bank_equals_setpoint_step_on_random_targets():
    rng = np.random.default_rng(5)
    robot, dt = default_robot(), 1e-3
    lim = MastLimits.from_params(robot, SimParams().actuators)
    bank = SetpointBank(lim.rate.tolist(), lim.accel.tolist(), dt)
    pos, vel = np.zeros(6), np.zeros(6)
    bank.reset(pos.tolist())
    target = pos.copy()
    arrived = 0
    for k in range(14000):  # the last targets are reached (heights need up to 8 s)
        if k % 173 == 0 and k < 4000:  # new targets, some elements unchanged, some a hair away
            target = np.where(
                rng.random(6) < 0.3, target, rng.uniform(lim.low, lim.high)
            ) + np.where(rng.random(6) < 0.1, 1e-13, 0.0)
            bank.set_target(target.tolist())
        bank.advance()
        pos, vel = setpoint_step(pos, vel, target, lim.rate, lim.accel, dt)
        np.testing.assert_allclose(bank.pos, pos, rtol=0, atol=1e-12)
        np.testing.assert_allclose(bank.vel, vel, rtol=0, atol=1e-12)
        arrived += int(np.sum(pos == target))
    assert arrived > 1000 and not bank.moving


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_setpoint_bank_equals_setpoint_step_on_edge_states(sign):
    """One step from states that reach each branch of the law: at rest on target, passing
    through it, a residual error below / above 1e-12 while moving away at ≤ a·dt after the
    step, and at the rate limit far away."""
    rate, accel, dt = 0.5, 2.0, 1e-3
    cases = [  # (pos, vel, target)
        (0.1, 0.0, 0.1),
        (0.1, 0.001, 0.1),
        (0.1, -0.003, 0.1 + 1e-13),
        (0.1, -0.003, 0.1 + 5e-10),
        (0.1, -0.01, 0.1 + 1e-13),
        (0.0, 0.5, 0.3),
        (0.0, 0.0, 1e-13),
    ]
    pos, vel, tgt = (sign * np.array(c) for c in zip(*cases, strict=True))
    bank = SetpointBank([rate] * len(cases), [accel] * len(cases), dt)
    bank.set_state((pos.tolist(), vel.tolist(), tgt.tolist(), True))
    bank.advance()
    p, v = setpoint_step(pos, vel, tgt, rate, accel, dt)
    np.testing.assert_array_equal(bank.pos, p)
    np.testing.assert_array_equal(bank.vel, v)
    # the cases do reach the branches: arrived exactly on the tiny error, not on 5e-10
    assert p[2] == tgt[2] and v[2] == 0.0 and p[3] != tgt[3] and p[0] == tgt[0]


def test_substep_loop_winch_update_equals_winch_bank_bit_for_bit():
    """The loop's inlined winch update gives the rest lengths and drum speeds of
    WinchBank.advance fed the same per-substep commands (ramped, held, rate-limited)."""
    rng = np.random.default_rng(9)
    with UcprSim() as sim:
        sim.reset((0.0, 0.0, 0.3))
        w, dt = sim.robot.winch, sim.params.physics_dt_s
        bank = WinchBank(w.rate_max_m_s, w.accel_max_m_s2, w.lag_s, dt)
        st = sim.state()
        bank.reset(st.rest_length_m.tolist())
        prev = st.rest_length_m.tolist()
        for k in range(60):
            cmd = st.rest_length_m + rng.choice([1e-5, 1e-3, 0.02]) * rng.standard_normal(3)
            cmd = cmd.tolist()
            interpolate = bool(k % 2)
            n = int(rng.integers(1, 25))
            rows = (
                [[prev[i] + (j + 1) / n * (cmd[i] - prev[i]) for i in range(3)] for j in range(n)]
                if interpolate
                else [cmd] * n
            )
            sim.step(cmd, n_substeps=n, interpolate=interpolate)
            for row in rows:
                bank.advance(*row)
            st, prev = sim.state(), cmd
            assert st.rest_length_m.tolist() == bank.l0_m
            assert st.winch_rate_m_s.tolist() == bank.v_m_s

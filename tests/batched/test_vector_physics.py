"""The batched physics equals ``UcprSim`` (PyBullet) substep for substep."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ucpr_gym.batched.kernel import AVAILABLE
from ucpr_gym.batched.physics import BatchedUcpr
from ucpr_gym.batched.statics import equilibrium_positions
from ucpr_gym.envs.randomization import Randomization
from ucpr_gym.model.kinematics import cable_vectors, make_q
from ucpr_gym.model.statics import equilibrium_position
from ucpr_gym.params import default_robot
from ucpr_gym.settings import ActuatorParams, SensorParams, SimParams
from ucpr_gym.sim import UcprSim

P0 = np.array([0.01, -0.02, 0.28])


def _robots(n, seed):
    rng = np.random.default_rng(seed)
    rand = Randomization()
    return [rand.sample(default_robot(), SensorParams(), rng).robot for _ in range(n)]


BACKENDS = ["numpy", pytest.param("numba", marks=pytest.mark.skipif(not AVAILABLE, reason="numba"))]


@pytest.fixture(params=BACKENDS)
def backend(request):
    return request.param


def _run(
    robots, commands, mast_targets=None, params=None, starts=None, substeps=1, backend="numpy"
):
    """Drive N UcprSims and one BatchedUcpr with the same commands (steps, N, 3); returns the
    largest deviations of positions, tensions, mast joints and efforts, and both event lists."""
    n = len(robots)
    params = params or SimParams()
    sims = [UcprSim(r, params, SensorParams.ideal()) for r in robots]
    batch = BatchedUcpr(n, robots[0], params, backend=backend)
    rng = np.random.default_rng(1)
    starts = starts or [
        (P0 + rng.uniform(-0.01, 0.01, 3), rng.uniform(-3e-3, 3e-3, 3), rng.uniform(-2e-3, 2e-3, 3))
        for _ in range(n)
    ]
    for i, (sim, (p, a, h)) in enumerate(zip(sims, starts, strict=True)):
        sim.reset(p, a, h)
        batch.reset_one(i, robots[i], p, a, h)
    l0 = np.array([s.state().rest_length_m for s in sims])
    dev = dict.fromkeys(("p", "v", "tension", "mast", "effort", "rest"), 0.0)
    ev_sim, ev_batch = [], []
    try:
        for k, cmd in enumerate(commands):
            cmd = l0 + cmd
            if mast_targets is not None and k in mast_targets:
                tgt = mast_targets[k]
                batch.set_mast_targets(tgt)
                ev = [
                    s.step(c, tgt[i, :3], tgt[i, 3:], n_substeps=substeps, interpolate=True)
                    for i, (s, c) in enumerate(zip(sims, cmd, strict=True))
                ]
            else:
                ev = [
                    s.step(c, n_substeps=substeps, interpolate=True)
                    for s, c in zip(sims, cmd, strict=True)
                ]
            eb = batch.step(cmd, substeps)
            ev_sim.append(np.array([e.tension_min_n for e in ev]))
            ev_batch.append(eb.tension_min_n)
            st = [s.state() for s in sims]
            bs = batch.state()

            def upd(key, a, b):
                dev[key] = max(dev[key], float(np.max(np.abs(a - b))))

            upd("p", np.array([s.p_m for s in st]), bs.p_m)
            upd("v", np.array([s.v_m_s for s in st]), bs.v_m_s)
            upd("tension", np.array([s.tension_n for s in st]), bs.tension_n)
            upd("rest", np.array([s.rest_length_m for s in st]), bs.rest_length_m)
            upd(
                "mast",
                np.array([s.q[3:] for s in st]),
                np.hstack([bs.mast_angle_rad, bs.mast_height_m]),
            )
            upd(
                "effort",
                np.array([np.r_[s.mast_torque_n_m, s.mast_force_n] for s in st]),
                np.hstack([bs.mast_torque_n_m, bs.mast_force_n]),
            )
    finally:
        for s in sims:
            s.close()
    return dev, np.array(ev_sim), np.array(ev_batch)


def _wiggle(steps, n, amp_m, seed):
    rng = np.random.default_rng(seed)
    f = rng.uniform(0.5, 3.0, (n, 3))
    ph = rng.uniform(0, 2 * np.pi, (n, 3))
    t = np.arange(steps)[:, None, None] * 0.02
    return amp_m * np.sin(2 * np.pi * f * t + ph)


def test_static_hold_stays_put(backend):
    robots = _robots(3, 0)
    dev, _, _ = _run(robots, np.zeros((200, 3, 3)), substeps=5, backend=backend)
    assert dev["p"] < 1e-12 and dev["tension"] < 1e-7 and dev["mast"] < 1e-15


def test_randomised_robots_follow_commands(backend):
    robots = _robots(4, 1)
    dev, _, _ = _run(robots, _wiggle(150, 4, 2e-3, 2), substeps=20, backend=backend)
    assert dev["p"] < 1e-10, dev
    assert dev["v"] < 1e-8, dev
    assert dev["tension"] < 1e-6, dev
    assert dev["effort"] < 1e-6, dev


def test_slack_cables_match(backend):
    robots = _robots(3, 3)
    cmd = _wiggle(120, 3, 4e-3, 4) + np.array([0.0, 0.0, 0.02])  # lengthen: slack, then taut
    cmd[60:] = _wiggle(60, 3, 4e-3, 5)
    dev, ev_sim, ev_batch = _run(robots, cmd, substeps=20, backend=backend)
    assert np.any(ev_sim <= 0.0), "the commands must slacken a cable"
    np.testing.assert_array_equal(ev_sim <= 0.0, ev_batch <= 0.0)
    assert dev["p"] < 1e-9 and dev["tension"] < 1e-5, dev


def test_moving_masts_match(backend):
    robots = _robots(2, 6)
    targets = {
        5: np.array([[0.1, -0.05, 0.02, 0.02, 0.0, -0.01], [-0.08, 0.03, 0.0, -0.015, 0.01, 0.0]]),
        60: np.array([[0.0, 0.0, 0.05, 0.0, 0.01, 0.0], [0.02, 0.03, -0.02, 0.0, 0.0, 0.01]]),
    }
    dev, _, _ = _run(
        robots, _wiggle(120, 2, 1e-3, 7), mast_targets=targets, substeps=20, backend=backend
    )
    assert dev["p"] < 1e-10 and dev["mast"] < 1e-12 and dev["effort"] < 1e-6, dev


@pytest.mark.parametrize("velocity_gain", [1.0, 0.6])
def test_force_limited_mast_motors_match(velocity_gain, backend):
    """Motors too weak for the cable load: the impulse clamps and the masts give way."""
    nominal = default_robot()
    weak = nominal.replace(mast=replace(nominal.mast, torque_max_n_m=0.5, force_max_n=205.0))
    params = SimParams(actuators=ActuatorParams(mast_velocity_gain=velocity_gain))
    dev, _, _ = _run(
        [weak, weak], _wiggle(60, 2, 1e-3, 8), params=params, substeps=20, backend=backend
    )
    assert dev["p"] < 1e-9 and dev["mast"] < 1e-11 and dev["effort"] < 1e-6, dev


def test_independent_robots_do_not_interact():
    """A robot's trajectory does not depend on the others in the batch."""
    robots = _robots(3, 9)
    cmd = _wiggle(50, 3, 2e-3, 10)
    one = BatchedUcpr(1, robots[1])
    many = BatchedUcpr(3, robots[0])
    for i, r in enumerate(robots):
        many.reset_one(i, r, P0, np.zeros(3), np.zeros(3))
    one.reset_one(0, robots[1], P0, np.zeros(3), np.zeros(3))
    l0 = many.l0.copy()
    for c in cmd:
        many.step(l0 + c, 20)
        one.step(l0[1:2] + c[1:2], 20)
    np.testing.assert_array_equal(many.state().p_m[1], one.state().p_m[0])


@pytest.mark.skipif(not AVAILABLE, reason="needs numba")
def test_compiled_loop_equals_the_numpy_laws():
    """The compiled substep loop (a copy of the cable and winch laws) equals the numpy path,
    which calls the laws of ucpr_gym.laws, step by step on random robots, states and
    commands with slack cables and winches at their rate and acceleration limits."""
    robots = _robots(64, 11)
    rng = np.random.default_rng(12)
    fast, slow = (BatchedUcpr(64, robots[0], backend=b) for b in ("numba", "numpy"))
    for i, r in enumerate(robots):
        p, ang = P0 + rng.uniform(-0.05, 0.05, 3), rng.uniform(-3e-3, 3e-3, 3)
        for b in (fast, slow):
            b.reset_one(i, r, p, ang, np.zeros(3))
    v0 = rng.normal(0.0, 0.05, (64, 3))
    fast.v[:], slow.v[:] = v0, v0
    l0 = fast.l0.copy()
    slack_seen = limit_seen = False
    for step in range(40):
        cmd = l0 + rng.normal(0.0, 0.004, (64, 3)) + 0.03 * (step % 10 < 2)
        rate_before = slow.wrate.copy()
        ef, es = fast.step(cmd, 20, interpolate=step % 2 == 0), slow.step(cmd, 20, step % 2 == 0)
        slack_seen |= bool(es.slack.any())
        # acceleration-limited all step long: the drum rate changed by 20·a_max·dt
        accel_dt = 20 * slow.w_accel * slow.dt
        limit_seen |= bool(np.any(np.abs(slow.wrate - rate_before) >= accel_dt - 1e-12))
        for a, b in ((fast.p, slow.p), (fast.v, slow.v), (fast.l0, slow.l0)):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
        np.testing.assert_allclose(ef.tension_min_n, es.tension_min_n, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(ef.tension_max_n, es.tension_max_n, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(fast.efforts(), slow.efforts(), rtol=1e-12, atol=1e-9)
        # Start the next step from the same state: rounding differences (1e-16) grow through
        # slack impacts over many steps; the laws' equality is per step.
        fast.p, fast.v, fast.l0, fast.wrate = (
            x.copy() for x in (slow.p, slow.v, slow.l0, slow.wrate)
        )
    assert slack_seen and limit_seen
    assert fast.compiled_steps >= 15  # the compiled loop ran (not only the numpy fallback)


def test_batched_equilibrium_equals_the_single_solver():
    """Newton on the cable law (vector.statics) finds equilibrium_position's answer."""
    robots = _robots(32, 13)
    rng = np.random.default_rng(14)
    batch = BatchedUcpr(32, robots[0])
    ang = rng.uniform(-3e-3, 3e-3, (32, 3))
    hgt = rng.uniform(-2e-3, 2e-3, (32, 3))
    guess = P0 + rng.uniform(-0.05, 0.05, (32, 3))
    nominal = default_robot()
    # rest lengths that hold the nominal robot at the guess (pre-stretched), like a plan
    length = np.linalg.norm(cable_vectors(nominal, make_q(guess)), axis=-1)
    rest = length / (1.0 + 15.0 / nominal.cable.stiffness_ea_n)
    for i, r in enumerate(robots):
        batch.place_masts(i, r, ang[i], hgt[i])
    ea = np.array([[r.cable.stiffness_ea_n] for r in robots])
    weight = np.array([r.end_effector_mass_kg * r.gravity_m_s2 for r in robots])
    p, ok = equilibrium_positions(batch.pulley_minus_offset(np.arange(32)), rest, ea, weight, guess)
    assert ok.all()
    for i, r in enumerate(robots):
        single = equilibrium_position(r, rest[i], guess[i], ang[i], hgt[i])
        np.testing.assert_allclose(p[i], single, rtol=0, atol=1e-12)
    # a pose no taut equilibrium is near: reported, not returned as converged
    _, ok = equilibrium_positions(
        batch.pulley_minus_offset(np.arange(2)), rest[:2] * 3.0, ea[:2], weight[:2], guess[:2]
    )
    assert not ok.any()


def test_compiled_setpoint_steps_equal_the_law_bit_for_bit():
    """Random set-points, some at rest on their targets, some arriving within the steps,
    rate- and acceleration-limited: n compiled steps equal n calls of setpoint_step."""
    from ucpr_gym.batched import kernel
    from ucpr_gym.laws import setpoint_step

    rng = np.random.default_rng(5)
    n = 64
    pos = rng.uniform(-0.3, 0.3, (n, 6))
    vel = rng.uniform(-0.2, 0.2, (n, 6))
    target = rng.uniform(-0.3, 0.3, (n, 6))
    target[:8] = pos[:8]
    vel[:8] = 0.0  # at rest on the target
    target[8:16] = pos[8:16] + rng.uniform(-1e-4, 1e-4, (8, 6))  # arrive within the steps
    rate = np.tile([0.5, 0.5, 0.5, 0.05, 0.05, 0.05], (n, 1))
    accel = np.tile([2.0, 2.0, 2.0, 0.5, 0.5, 0.5], (n, 1))
    want_p, want_v = pos.copy(), vel.copy()
    for _ in range(40):
        want_p, want_v = setpoint_step(want_p, want_v, target, rate, accel, 1e-3)
    got_p, got_v = pos.copy(), vel.copy()
    kernel.setpoint_steps(got_p, got_v, target, rate, accel, 1e-3, 40)
    np.testing.assert_array_equal(got_p, want_p)
    np.testing.assert_array_equal(got_v, want_v)
    assert (got_p[8:16] == target[8:16]).any() and (got_p[16:] != target[16:]).any()


def test_compiled_moving_masts_equal_the_numpy_laws():
    """The compiled moving-mast loop against the numpy substeps: randomised robots, mast
    targets changing (moving, arriving, at rest), slack and force-limited motors; each step
    from the numpy path's state, to 1e-12 (libm's cos/sin and the unrolled sums may round the
    last bit differently from numpy's, which slack transitions amplify over many steps)."""
    from ucpr_gym.batched import kernel

    if not kernel.AVAILABLE:
        pytest.skip("numba is not installed")
    nominal = default_robot()
    weak = nominal.replace(mast=replace(nominal.mast, torque_max_n_m=0.5, force_max_n=205.0))
    robots = [*_robots(3, 11), weak]
    sims = {b: BatchedUcpr(4, nominal, backend=b) for b in ("numpy", "numba")}
    p0 = np.array([0.0, 0.0, 0.3])
    for sim in sims.values():
        for i, r in enumerate(robots):
            sim.reset_one(i, r, p0, np.zeros(3), np.zeros(3))
    rng = np.random.default_rng(2)
    base = sims["numpy"].prev_cmd.copy()
    for step in range(60):
        if step % 15 == 0:
            targets = rng.uniform(-1, 1, (4, 6)) * [0.3, 0.3, 0.3, 0.05, 0.05, 0.05]
            targets[0] = 0.0  # robot 0 rests
            for sim in sims.values():
                sim.set_mast_targets(targets)
        cmd = base + rng.normal(0, 2e-3, (4, 3)) + (0.02 if step == 30 else 0.0)  # slack
        a, b = sims["numpy"], sims["numba"]
        for name in ("p", "v", "q", "qd", "l0", "wrate", "sp_pos", "sp_vel", "prev_cmd"):
            setattr(b, name, getattr(a, name).copy())
        b.geometry.valid = False
        events = {name: sim.step(cmd, 20) for name, sim in sims.items()}
        for name in ("p", "v", "q", "qd", "l0", "wrate", "sp_pos", "sp_vel"):
            np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=0, atol=1e-12)
        np.testing.assert_allclose(
            events["numba"].tension_min_n, events["numpy"].tension_min_n, rtol=0, atol=1e-7
        )
        np.testing.assert_array_equal(events["numba"].slack, events["numpy"].slack)
        np.testing.assert_allclose(b.efforts(), a.efforts(), rtol=0, atol=1e-7)
    assert sims["numba"].compiled_steps > 0

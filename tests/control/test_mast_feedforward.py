"""The winch feedforward of UCPR-Masts-v0 against the UCPR-v0 feedforward and against the
pre-stretched inverse kinematics of the moved pose, computed here from the geometry."""

from __future__ import annotations

import numpy as np
import pytest

from ucpr_gym.control.feedforward import FeedforwardExecutor
from ucpr_gym.envs.masts.feedforward import BatchedMastFeedforward, MastFeedforward, solve3
from ucpr_gym.envs.masts.v0 import UcprMastsEnv


@pytest.fixture(scope="module")
def setup():
    env = UcprMastsEnv()
    ref, dt = env.reference, env.dt
    t = np.minimum(np.arange(env.episode_steps + 1) * dt, ref.duration_s)
    plan = FeedforwardExecutor(env.nominal, ref).plan(t)  # the UCPR-v0 feedforward
    acc = ref.sample(t)[2]
    yield env, plan, acc
    env.close()


def _feedforward(env, plan, acc) -> MastFeedforward:
    return MastFeedforward(env.nominal, plan, acc, env.dt, env.limits, env.sim_params.physics_dt_s)


def _rest_length(robot, p_m, a_m_s2, masts) -> np.ndarray:
    """L / (1 + T/EA) of pose ``p_m`` with mast offsets ``masts`` (6,), written out: pulleys
    on the mast circle, attachments on the platform circle, ``U T = m (a + g e_z)``."""
    th0, h0 = np.asarray(robot.mast_angles_rad), np.asarray(robot.mast_heights_m)
    th, r = th0 + masts[:3], robot.base_radius_m
    pulley = np.stack([r * np.cos(th), r * np.sin(th), h0 + masts[3:]], axis=-1)
    rp = robot.platform_radius_m
    attach = p_m + np.stack(
        [rp * np.cos(th0), rp * np.sin(th0), np.full(3, robot.platform_offset_m)], axis=-1
    )
    cable = pulley - attach
    length = np.linalg.norm(cable, axis=-1)
    rhs = robot.end_effector_mass_kg * (np.asarray(a_m_s2) + [0.0, 0.0, robot.gravity_m_s2])
    tension = np.linalg.solve((cable / length[:, None]).T, rhs)
    return length / (1.0 + tension / robot.cable.stiffness_ea_n)


def test_masts_at_nominal_give_the_ucpr_v0_feedforward(setup):
    env, plan, acc = setup
    ff = _feedforward(env, plan, acc)
    ks = range(1, env.episode_steps + 1)
    got = np.array([ff.command(k, np.zeros(6), np.zeros(6)) for k in ks])
    np.testing.assert_array_equal(got, plan.command_m[1:])


def test_rest_length_helper_matches_the_plan(setup):
    """Guard of the test's own geometry: at nominal it reproduces the plan's rest lengths."""
    env, plan, acc = setup
    for k in (0, 137, 600):
        got = _rest_length(env.nominal, plan.p_m[k], acc[k], np.zeros(6))
        np.testing.assert_allclose(got, plan.rest_length_m[k], rtol=1e-13)


def test_moving_masts_add_the_rest_length_change_and_its_lag_term(setup):
    env, plan, acc = setup
    robot, dt, lim = env.nominal, env.dt, env.limits
    n_sub = round(dt / env.sim_params.physics_dt_s)
    h = env.sim_params.physics_dt_s
    # From rest towards far targets the set-points accelerate at the limit for all n_sub
    # substeps (v_i = i·a·h stays below the rate limit): they move a·h²·n(n+1)/2.
    assert np.all(lim.accel * h * n_sub < lim.rate)
    target = np.where(np.arange(6) % 2 == 0, lim.high, lim.low)
    move = np.sign(target) * lim.accel * h**2 * n_sub * (n_sub + 1) / 2
    measured = np.array([0.05, -0.1, 0.2, 0.03, -0.02, 0.01])
    for k in (1, 250, 700):
        ff = _feedforward(env, plan, acc)
        got = ff.command(k, target, measured)
        delta = [
            _rest_length(robot, plan.p_m[j], acc[j], measured + c * move) - plan.rest_length_m[j]
            for c, j in enumerate((k - 1, k, k + 1))
        ]
        lag = robot.winch.lag_s * (delta[2] - delta[0]) / (2 * dt)
        want = plan.command_m[k] + delta[1] + lag
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
        assert np.abs(delta[1]).max() > 1e-3 and np.abs(lag).max() > 1e-7  # both terms matter


def test_shadow_setpoints_keep_their_speed_until_reset(setup):
    env, plan, acc = setup
    target, now = env.limits.high.copy(), np.zeros(6)
    ff = _feedforward(env, plan, acc)
    first = ff.command(1, target, now)
    second = ff.command(2, target, now)  # the set-points are already moving
    from_rest = _feedforward(env, plan, acc).command(2, target, now)
    assert np.abs(second - plan.command_m[2]).max() > np.abs(from_rest - plan.command_m[2]).max()
    ff.reset()
    np.testing.assert_array_equal(ff.command(1, target, now), first)


def _command_composed(ff: MastFeedforward, k: int, target, measured) -> np.ndarray:
    """The command as the model's functions compose it (make_q → solve_tensions →
    cable_lengths → pre-stretch at the three poses, the shadow always advanced)."""
    bank = ff._bank
    before = np.array(bank.pos)
    bank.set_target(np.asarray(target).tolist())
    for _ in range(ff.n_sub):
        bank.advance()
    move = np.array(bank.pos) - before
    idx = np.minimum(np.array([k - 1, k, k + 1]), len(ff.plan.p_m) - 1)
    masts = measured + np.outer([0.0, 1.0, 2.0], move)
    delta = ff.rest_lengths_reference(idx, masts) - ff.plan.rest_length_m[idx]
    return ff.plan.command_m[k] + delta[1] + ff._lag * (delta[2] - delta[0]) / (2 * ff.dt)


def test_one_pass_rest_lengths_equal_the_model_composition_bit_for_bit(setup):
    env, plan, acc = setup
    ff = _feedforward(env, plan, acc)
    rng = np.random.default_rng(11)
    lim = env.limits
    for _ in range(500):
        idx = rng.integers(0, env.episode_steps + 1, 3)
        masts = rng.uniform(lim.low, lim.high, (3, 6))
        np.testing.assert_array_equal(
            ff.rest_lengths(idx, masts), ff.rest_lengths_reference(idx, masts)
        )


def test_command_equals_the_composed_command_bit_for_bit_with_moving_and_resting_shadow(setup):
    """Targets that jump, are held (the shadow arrives and rests: the fast branch) and jump
    again, with noisy readings; every command equals the composed one exactly."""
    env, plan, acc = setup
    fast, slow = _feedforward(env, plan, acc), _feedforward(env, plan, acc)
    rng = np.random.default_rng(12)
    lim = env.limits
    target, resting = np.zeros(6), 0
    for k in range(1, env.episode_steps + 1):
        if k % 150 == 1:
            target = rng.uniform(lim.low, lim.high) * 0.05
        measured = target * 0.5 + 1e-4 * rng.standard_normal(6)
        resting += int(not fast._bank.moving)
        np.testing.assert_array_equal(
            fast.command(k, target, measured), _command_composed(slow, k, target, measured)
        )
    assert resting > 100  # the resting branch ran


def test_solve3_equals_numpy_solve_bit_for_bit_and_raises_on_a_singular_system():
    rng = np.random.default_rng(4)
    a, b = rng.normal(size=(200, 3, 3)), rng.normal(size=(200, 3, 1))
    x = solve3(a, b)
    np.testing.assert_array_equal(x, np.linalg.solve(a, b))
    np.testing.assert_allclose(a @ x, b, atol=1e-9)
    singular = a[:3].copy()
    singular[1] = [[1.0, 2.0, 3.0], [1.0, 2.0, 3.0], [0.0, 0.0, 1.0]]  # two equal rows
    with pytest.warns(RuntimeWarning), pytest.raises(np.linalg.LinAlgError):
        solve3(singular, b[:3])


def test_command_without_a_target_keeps_the_last_one(setup):
    """``target=None`` (a decision holding its targets) gives the commands of giving the
    same target every step, through moves and rests."""
    env, plan, acc = setup
    held, given = _feedforward(env, plan, acc), _feedforward(env, plan, acc)
    rng = np.random.default_rng(13)
    target = np.zeros(6)
    for k in range(1, 400):
        new = k % 75 == 1
        if new:
            target = rng.uniform(env.limits.low, env.limits.high) * 0.05
        measured = target * 0.5 + 1e-4 * rng.standard_normal(6)
        np.testing.assert_array_equal(
            held.command(k, target if new else None, measured),
            given.command(k, target, measured),
        )
    assert held._bank.target == given._bank.target != [0.0] * 6


def test_batched_feedforward_equals_one_feedforward_per_robot_bit_for_bit(setup):
    """N robots with their own targets, readings and steps (one at rest on its targets, one
    given no new target): each row equals a MastFeedforward fed that robot's calls."""
    env, plan, acc = setup
    n = 4
    single = [_feedforward(env, plan, acc) for _ in range(n)]
    batch = BatchedMastFeedforward(_feedforward(env, plan, acc), n)
    rng = np.random.default_rng(3)
    k = np.array([1, 5, 40, 300])
    for step in range(12):
        target = rng.uniform(-1, 1, (n, 6)) * env.limits.high
        target[1] = 0.0  # robot 1 rests on its (nominal) targets
        given = target if step % 4 == 0 else None
        measured = rng.normal(0, 1e-3, (n, 6))
        got = batch.command(k, given, measured)
        for i in range(n):
            want = single[i].command(int(k[i]), None if given is None else given[i], measured[i])
            np.testing.assert_array_equal(got[i], want)
        k = k + 1
    mask = np.array([True, False, True, False])
    batch.reset(mask)
    for i in np.flatnonzero(mask):
        single[i].reset()
    measured = np.zeros((n, 6))
    got = batch.command(k, None, measured)
    for i in range(n):
        np.testing.assert_array_equal(got[i], single[i].command(int(k[i]), None, measured[i]))

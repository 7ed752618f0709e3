"""The winch feedforward of UCPR-Masts-v0 against the UCPR-v0 feedforward and against the
pre-stretched inverse kinematics of the moved pose, computed here from the geometry."""

from __future__ import annotations

import numpy as np
import pytest

from ucpr_gym.envs.mast_feedforward import MastFeedforward
from ucpr_gym.envs.masts import UcprMastsEnv

try:  # the feedforward executor moves from ucpr_gym.sim to ucpr_gym.control in the refactor
    from ucpr_gym.control.feedforward import FeedforwardExecutor
except ImportError:  # pragma: no cover - before the move
    from ucpr_gym.control.feedforward import FeedforwardExecutor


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

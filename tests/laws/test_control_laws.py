"""The vectorised control laws against their formulas: hand-computed values, slack and limit
edge cases, broadcasting over a batch, and no pybullet on their import path."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from ucpr_gym.laws import (
    MastLimits,
    cable_length_rate_m_s,
    cable_tension_n,
    prestretched_rest_length_m,
    prestretched_rest_length_rate_m_s,
    setpoint_step,
    stretched_length_m,
    winch_step,
)
from ucpr_gym.settings import ActuatorParams

# --- cable law ------------------------------------------------------------------------------


def test_cable_tension_hand_values():
    # EA·(L − L0)/L0 = 1e5·0.001/0.5 = 200 N; c·L̇ = 50·0.1 = 5 N
    assert cable_tension_n(0.501, 0.5, 0.0, 1e5, 50.0) == pytest.approx(200.0, rel=1e-12)
    assert cable_tension_n(0.501, 0.5, 0.1, 1e5, 50.0) == pytest.approx(205.0, rel=1e-12)
    assert cable_tension_n(0.501, 0.5, -0.1, 1e5, 50.0) == pytest.approx(195.0, rel=1e-12)


def test_cable_tension_slack_and_unilateral():
    # slack (L < L0 and L == L0): exactly 0, even while the damper term would pull
    assert cable_tension_n(0.499, 0.5, 10.0, 1e5, 50.0) == 0.0
    assert cable_tension_n(0.5, 0.5, 10.0, 1e5, 50.0) == 0.0
    # taut but shortening fast: the damper would push, a rope cannot
    assert cable_tension_n(0.5001, 0.5, -1.0, 1e5, 50.0) == 0.0  # 20 − 50 < 0


def test_cable_tension_broadcasts_over_a_batch_with_per_robot_parameters(rng):
    length = 0.5 + 1e-4 * rng.standard_normal((4, 5, 3))
    rest = np.full((4, 5, 3), 0.5)
    rate = 0.01 * rng.standard_normal((4, 5, 3))
    ea = rng.uniform(5e4, 2e5, (4, 1, 1))  # one stiffness per robot
    c = rng.uniform(0.0, 100.0, (4, 1, 1))
    got = cable_tension_n(length, rest, rate, ea, c)
    assert got.shape == (4, 5, 3)
    for idx in np.ndindex(got.shape):
        el, r, ld = length[idx], rest[idx], rate[idx]
        k, d = ea[idx[0], 0, 0], c[idx[0], 0, 0]
        want = max(0.0, k * (el - r) / r + d * ld) if el > r else 0.0
        assert got[idx] == want
    assert np.any(got == 0.0) and np.any(got > 0.0)


def test_cable_length_rate_is_the_derivative_of_the_length(rng):
    a, b = rng.standard_normal((6, 3)), rng.standard_normal((6, 3))
    va, vb = rng.standard_normal((6, 3)), rng.standard_normal((6, 3))
    h = 1e-6
    fd = (np.linalg.norm(a + h * va - b - h * vb, axis=-1) - np.linalg.norm(a - b, axis=-1)) / h
    np.testing.assert_allclose(cable_length_rate_m_s(a - b, va, vb), fd, atol=1e-5)
    assert cable_length_rate_m_s([0.0, 0.0, 2.0], [0.0, 0.0, 0.3], [0.0, 0.0, 0.1]) == (
        pytest.approx(0.2)
    )


def test_prestretch_inverts_the_stretch_and_the_cable_law(rng):
    length = rng.uniform(0.3, 0.8, (7, 3))
    tension = rng.uniform(1.0, 150.0, (7, 3))
    ea = 1e5
    rest = prestretched_rest_length_m(length, tension, ea)
    np.testing.assert_allclose(rest, length / (1.0 + tension / ea), rtol=0, atol=0)
    np.testing.assert_allclose(stretched_length_m(rest, tension, ea), length, rtol=1e-15)
    # the static cable law at the pre-stretched rest length gives the tension back
    np.testing.assert_allclose(cable_tension_n(length, rest, 0.0, ea, 0.0), tension, rtol=1e-9)
    assert prestretched_rest_length_m(0.6, 100.0, 1e5) == pytest.approx(0.6 / 1.001)


# --- winch ----------------------------------------------------------------------------------


def test_winch_step_hand_values():
    dt = 1e-3
    # small error: first-order lag, L0 moves by dt/τ of the error (v from rest: accel-limited)
    l0, v = winch_step(0.5, 0.0, 0.5001, 0.5, 5.0, 0.02, dt)
    assert v == pytest.approx(1e-4 / 0.02) and l0 == pytest.approx(0.5 + 1e-4 / 0.02 * dt)
    # big error: the acceleration limit holds the velocity change to a·dt
    l0, v = winch_step(0.5, 0.0, 0.9, 0.5, 5.0, 0.02, dt)
    assert v == pytest.approx(5e-3) and l0 == pytest.approx(0.5 + 5e-6)
    # at speed: the rate limit clips the demand
    l0, v = winch_step(0.5, 0.499, 0.9, 0.5, 5.0, 0.02, dt)
    assert v == pytest.approx(0.5) and l0 == pytest.approx(0.5005)
    # τ < dt acts as τ = dt: the demand is the error over one step
    _, v = winch_step(0.5, 0.0, 0.5000001, 0.5, 1e9, 0.0, dt)
    assert v == pytest.approx(1e-7 / dt)


def test_winch_step_returns_new_arrays_and_broadcasts(rng):
    l0, v = np.full((5, 3), 0.5), np.zeros((5, 3))
    cmd = 0.5 + 0.01 * rng.standard_normal((5, 3))
    lag = rng.uniform(0.0, 0.05, (5, 1))  # one lag per robot
    l1, v1 = winch_step(l0, v, cmd, 0.5, 5.0, lag, 1e-3)
    assert l1.shape == v1.shape == (5, 3) and np.all(l0 == 0.5) and np.all(v == 0.0)
    for i in range(5):
        a, b = winch_step(l0[i], v[i], cmd[i], 0.5, 5.0, float(lag[i, 0]), 1e-3)
        np.testing.assert_array_equal(l1[i], a)
        np.testing.assert_array_equal(v1[i], b)


# --- set-points -----------------------------------------------------------------------------


def test_setpoint_step_hand_values():
    dt = 1e-3
    # from rest far away: the acceleration limit
    p, v = setpoint_step(0.0, 0.0, 1.0, 0.5, 2.0, dt)
    assert v == pytest.approx(2e-3) and p == pytest.approx(2e-6)
    # at the rate limit far away: cruise
    p, v = setpoint_step(0.0, 0.5, 1.0, 0.5, 2.0, dt)
    assert v == 0.5 and p == pytest.approx(5e-4)
    # near the target at speed: braking demand sqrt(2·a·|e|) < v
    p, v = setpoint_step(0.0, 0.5, 0.01, 0.5, 2.0, dt)
    assert v == pytest.approx(0.5 - 2e-3)
    # a step that would pass the target lands on it at rest
    p, v = setpoint_step(0.9999, 0.2, 1.0, 0.5, 2.0, dt)
    assert p == 1.0 and v == 0.0
    # negative direction, symmetric
    p, v = setpoint_step(0.0, 0.0, -1.0, 0.5, 2.0, dt)
    assert v == pytest.approx(-2e-3) and p == pytest.approx(-2e-6)


def test_setpoint_at_rest_on_target_does_not_move_and_tiny_errors_arrive():
    p, v = setpoint_step(0.3, 0.0, 0.3, 0.5, 2.0, 1e-3)
    assert p == 0.3 and v == 0.0
    p, v = setpoint_step(0.3, 1e-4, 0.3 + 1e-13, 0.5, 2.0, 1e-3)  # |e| < 1e-12, v ≤ a·dt
    assert p == 0.3 + 1e-13 and v == 0.0


def test_setpoint_trajectory_never_overshoots_and_stops_on_target():
    pos, vel = np.zeros(6), np.zeros(6)
    target = np.array([0.3, -0.2, 0.0, 0.1, -0.05, 0.02])
    rate, accel = np.array([0.5] * 3 + [0.05] * 3), np.array([2.0] * 3 + [0.5] * 3)
    trace = [pos]
    for _ in range(6000):
        pos, vel = setpoint_step(pos, vel, target, rate, accel, 1e-3)
        trace.append(pos)
    t = np.array(trace)
    np.testing.assert_array_equal(t[-1], target)
    assert np.all(vel == 0.0)
    sign = np.sign(target)
    assert np.all(sign * t <= sign * target + 0.0)  # never past the target
    assert np.all(np.abs(np.diff(t, axis=0)) <= rate * 1e-3 + 1e-15)


def test_setpoint_step_broadcasts_over_a_batch(rng):
    pos = rng.uniform(-0.2, 0.2, (4, 6))
    vel = rng.uniform(-0.05, 0.05, (4, 6))
    target = rng.uniform(-0.2, 0.2, (4, 6))
    rate, accel = rng.uniform(0.05, 0.5, (4, 1)), rng.uniform(0.5, 2.0, (4, 1))
    p, v = setpoint_step(pos, vel, target, rate, accel, 1e-3)
    for i in range(4):
        a, b = setpoint_step(pos[i], vel[i], target[i], rate[i, 0], accel[i, 0], 1e-3)
        np.testing.assert_array_equal(p[i], a)
        np.testing.assert_array_equal(v[i], b)


# --- mast limits ----------------------------------------------------------------------------


def test_mast_limits_from_params(robot):
    act = ActuatorParams(mast_angle_accel_max_rad_s2=3.0, mast_height_accel_max_m_s2=0.25)
    lim = MastLimits.from_params(robot, act)
    m = robot.mast
    ang, hgt = m.angle_travel_rad, m.height_travel_m
    np.testing.assert_array_equal(lim.low, [ang[0]] * 3 + [hgt[0]] * 3)
    np.testing.assert_array_equal(lim.high, [ang[1]] * 3 + [hgt[1]] * 3)
    np.testing.assert_array_equal(
        lim.rate, [m.angle_rate_max_rad_s] * 3 + [m.height_rate_max_m_s] * 3
    )
    np.testing.assert_array_equal(lim.accel, [3.0] * 3 + [0.25] * 3)
    default = MastLimits.from_params(robot)
    np.testing.assert_array_equal(default.accel, [2.0] * 3 + [0.5] * 3)


def test_control_and_settings_import_without_pybullet():
    code = (
        "import sys, ucpr_gym.laws, ucpr_gym.settings, ucpr_gym.masts.planner; "
        "sys.exit(1 if 'pybullet' in sys.modules else 0)"
    )
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


def test_prestretch_rate_is_the_derivative_of_the_prestretch(rng):
    length, l_dot = rng.uniform(0.3, 0.8, 5), rng.standard_normal(5)
    tension, t_dot = rng.uniform(1.0, 150.0, 5), 100.0 * rng.standard_normal(5)
    ea, h = 1e5, 1e-6
    fd = (
        prestretched_rest_length_m(length + h * l_dot, tension + h * t_dot, ea)
        - prestretched_rest_length_m(length - h * l_dot, tension - h * t_dot, ea)
    ) / (2 * h)
    got = prestretched_rest_length_rate_m_s(length, l_dot, tension, t_dot, ea)
    np.testing.assert_allclose(got, fd, rtol=1e-6, atol=1e-9)

"""Kinematics (paper eq. 1-8) against hand values, finite differences and FK/IK round trips."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ucpr_gym.model.kinematics import (
    anchor_points,
    cable_lengths,
    forward_kinematics,
    jacobian,
    make_q,
    mast_partials,
)
from ucpr_gym.model.workspace import sample_feasible_positions


def _random_q(robot, rng, n):
    p = sample_feasible_positions(robot, rng, n, margin_n=0.5)
    lo, hi = robot.mast.angle_travel_rad
    hlo, hhi = robot.mast.height_travel_m
    return make_q(p, rng.uniform(lo, hi, (n, 3)), rng.uniform(hlo, hhi, (n, 3)))


def test_lengths_by_hand_at_p0(robot):
    # P0 = (0, 0, 0.3): every cable spans (R - r) horizontally and H - z - h vertically.
    expected = math.hypot(0.5 - 0.05, 0.66 - 0.3 - 0.02)
    np.testing.assert_allclose(
        cable_lengths(robot, make_q([0, 0, 0.3])), [expected] * 3, rtol=0, atol=1e-15
    )


def test_lengths_by_hand_with_moved_mast(robot):
    # Mast 1 turned by +30 deg and raised 0.1 m; end-effector at (0.1, 0, 0.2).
    q = make_q([0.1, 0.0, 0.2], [math.pi / 6, 0, 0], [0.1, 0, 0])
    a1 = np.array([0.5 * math.cos(math.pi / 6), 0.5 * math.sin(math.pi / 6), 0.76])
    b1 = np.array([0.1 + 0.05, 0.0, 0.22])
    assert cable_lengths(robot, q)[0] == pytest.approx(np.linalg.norm(a1 - b1), abs=1e-15)
    np.testing.assert_allclose(anchor_points(robot, q)[0], a1, atol=1e-15)


def test_vectorised_shapes(robot, rng):
    q = _random_q(robot, rng, 12).reshape(3, 4, 9)
    assert cable_lengths(robot, q).shape == (3, 4, 3)
    assert jacobian(robot, q).shape == (3, 4, 3, 9)
    np.testing.assert_array_equal(cable_lengths(robot, q)[1, 2], cable_lengths(robot, q[1, 2]))


def test_jacobian_matches_central_differences(robot, rng):
    q = _random_q(robot, rng, 50)
    jac = jacobian(robot, q)
    eps = 1e-6
    num = np.empty_like(jac)
    for k in range(9):
        dq = np.zeros(9)
        dq[k] = eps
        num[..., k] = (cable_lengths(robot, q + dq) - cable_lengths(robot, q - dq)) / (2 * eps)
    rel = np.abs(jac - num).max() / np.abs(jac).max()
    assert rel <= 1e-6, rel
    # Structure: cable i depends only on its own mast.
    off = np.ones((3, 3), bool)
    np.fill_diagonal(off, False)
    assert np.all(jac[:, :, 3:6][:, off] == 0) and np.all(jac[:, :, 6:9][:, off] == 0)


def test_mast_partials_are_the_lengths_and_the_jacobians_mast_entries(robot, rng):
    """The online calibration's per-step kinematics equal the full functions bit for bit."""
    q = _random_q(robot, rng, 20).reshape(4, 5, 9)
    length, d_theta, d_height = mast_partials(robot, q)
    jac = jacobian(robot, q)
    idx = np.arange(3)
    np.testing.assert_array_equal(length, cable_lengths(robot, q))
    np.testing.assert_array_equal(d_theta, jac[..., idx, 3 + idx])
    np.testing.assert_array_equal(d_height, jac[..., idx, 6 + idx])
    with pytest.raises(ValueError, match="shape"):
        mast_partials(robot, np.zeros(8))


def test_jacobian_maps_velocities(robot, rng):
    # dl/dt = J qdot along a random straight motion.
    q0 = _random_q(robot, rng, 1)[0]
    qdot = rng.normal(size=9) * np.r_[0.05, 0.05, 0.05, 0.1, 0.1, 0.1, 0.02, 0.02, 0.02]
    h = 1e-6
    num = (cable_lengths(robot, q0 + h * qdot) - cable_lengths(robot, q0 - h * qdot)) / (2 * h)
    np.testing.assert_allclose(jacobian(robot, q0) @ qdot, num, rtol=1e-7, atol=1e-12)


def test_forward_kinematics_inverts_inverse(robot, rng):
    q = _random_q(robot, rng, 200)
    p = forward_kinematics(robot, cable_lengths(robot, q), q[:, 3:6], q[:, 6:9])
    np.testing.assert_allclose(p, q[:, :3], atol=1e-12)


def test_forward_kinematics_no_solution(robot):
    with pytest.raises(ValueError, match="spheres do not meet"):
        forward_kinematics(robot, np.array([0.1, 0.1, 0.1]))
    with pytest.raises(ValueError, match="finite and > 0"):
        forward_kinematics(robot, np.array([0.5, -0.5, 0.5]))
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 3\)"):
        forward_kinematics(robot, np.array([0.5, 0.5]))


def test_bad_q_shape(robot):
    with pytest.raises(ValueError, match=r"q must have shape \(\.\.\., 9\), got \(8,\)"):
        cable_lengths(robot, np.zeros(8))

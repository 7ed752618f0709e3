"""Dynamics (paper eq. 9-19): static balance, inverse dynamics, feasibility reports."""

from __future__ import annotations

import numpy as np
import pytest

from ucpr_gym.model.dynamics import (
    InfeasibleTensionError,
    gravity_vector,
    inverse_dynamics,
    mass_matrix,
    solve_tensions,
    tension_feasibility,
)
from ucpr_gym.model.kinematics import jacobian, make_q, unit_vectors
from ucpr_gym.model.workspace import (
    feasibility_margin,
    sample_feasible_positions,
    static_tensions,
)
from ucpr_gym.planning.paths.reference import Reference
from ucpr_gym.planning.paths.segments import paper_path


def test_mass_matrix_and_gravity_eq19(robot):
    m = mass_matrix(robot)
    np.testing.assert_array_equal(np.diag(m), [3, 3, 3, 5, 5, 5, 20, 20, 20])
    assert np.count_nonzero(m - np.diag(np.diag(m))) == 0
    np.testing.assert_allclose(gravity_vector(robot), [0, 0, 3 * 9.81, 0, 0, 0, *3 * [20 * 9.81]])


def test_static_tensions_balance_weight(robot, rng):
    p = sample_feasible_positions(robot, rng, 100)
    q = make_q(p, rng.uniform(-0.3, 0.3, (100, 3)), rng.uniform(-0.1, 0.1, (100, 3)))
    t = static_tensions(robot, q)
    force = np.einsum("nij,ni->nj", unit_vectors(robot, q), t)
    weight = np.array([0, 0, robot.end_effector_mass_kg * robot.gravity_m_s2])
    assert np.abs(force - weight).max() < 1e-9


def test_symmetric_pose_by_hand(robot):
    # At the axis each cable carries m_e g / (3 sin(elevation)).
    t = static_tensions(robot, make_q([0, 0, 0.3]))
    dz, dr = 0.66 - 0.3 - 0.02, 0.45
    np.testing.assert_allclose(t, 3 * 9.81 / (3 * dz / np.hypot(dr, dz)), rtol=1e-12)


def test_static_tensions_positive_along_paper_loop(robot):
    for method in ("unplanned", "quintic", "cycloid", "double_s"):
        ref = Reference(paper_path(), method)
        p = ref.sample(ref.times(0.05))[0]
        assert static_tensions(robot, make_q(p)).min() > robot.cable.tension_min_n


def test_inverse_dynamics_equation_of_motion(robot, rng):
    n = 40
    p = sample_feasible_positions(robot, rng, n, margin_n=5.0)
    q = make_q(p, rng.uniform(-0.3, 0.3, (n, 3)), rng.uniform(-0.1, 0.1, (n, 3)))
    qdd = rng.normal(size=(n, 9)) * 0.2
    res = inverse_dynamics(robot, q, qdd)
    q_act = np.zeros((n, 9))
    q_act[:, 3:6], q_act[:, 6:9] = res.mast_torques_n_m, res.mast_forces_n
    lhs = qdd @ mass_matrix(robot) + gravity_vector(robot)
    rhs = -np.einsum("nij,ni->nj", jacobian(robot, q), res.tensions_n) + q_act
    np.testing.assert_allclose(lhs, rhs, atol=1e-9)  # x, y, z rows carry no actuator effort


def test_mast_force_holds_mast_weight_plus_cable_pull(robot):
    q = make_q([0.0, 0.0, 0.3])
    res = inverse_dynamics(robot, q, np.zeros(9))
    uz = unit_vectors(robot, q)[:, 2]
    np.testing.assert_allclose(res.mast_forces_n, 20 * 9.81 + uz * res.tensions_n, rtol=1e-12)
    np.testing.assert_allclose(res.mast_torques_n_m, 0, atol=1e-12)  # cables radial at the axis


def test_infeasible_is_reported_never_negative(robot):
    # Accelerating downward faster than gravity needs cables that push.
    q = make_q(np.array([[0, 0, 0.3], [0.05, 0, 0.25], [0, 0, 0.3]]))
    qdd = make_q(np.array([[0, 0, 0], [0, 0, -15.0], [0, 0, 0]]))
    with pytest.raises(InfeasibleTensionError, match=r"3 sample\(s\).*t=0.100 s") as err:
        inverse_dynamics(robot, q, qdd, times_s=np.array([0.0, 0.1, 0.2]))
    rep = err.value.report
    assert rep.feasible.tolist() == [True, False, True]
    assert {v[0] for v in rep.violations} == {(1,)}
    assert all(v[2] < robot.cable.tension_min_n for v in rep.violations)
    raw = solve_tensions(robot, q, qdd)
    assert rep.margin_n[1] == pytest.approx(raw[1].min() - robot.cable.tension_min_n)


def test_over_tension_reported(robot):
    q = make_q([0.0, 0.0, 0.3])
    with pytest.raises(InfeasibleTensionError, match="above T_max"):
        inverse_dynamics(robot, q, make_q([0, 0, 200.0]))


def test_feasibility_margin_outside_triangle(robot):
    inside = feasibility_margin(robot, make_q([0.0, 0.0, 0.3]))
    outside = feasibility_margin(robot, make_q([-0.4, 0.0, 0.3]))  # beyond the anchor triangle
    assert inside > 0 > outside
    rep = tension_feasibility(robot, static_tensions(robot, make_q([-0.4, 0.0, 0.3])))
    assert not rep.all_feasible and rep.n_violations >= 1


def test_rejects_nonfinite(robot):
    with pytest.raises(ValueError, match="qdd contains non-finite"):
        inverse_dynamics(robot, make_q([0, 0, 0.3]), np.full(9, np.nan))

"""The simulator against the analytic model (docs/physics.md §11)."""

from __future__ import annotations

import numpy as np
import pytest

from ucpr_gym.control.feedforward import FeedforwardExecutor
from ucpr_gym.model.dynamics import inverse_dynamics, solve_tensions
from ucpr_gym.model.kinematics import anchor_points, make_q
from ucpr_gym.model.workspace import sample_feasible_positions
from ucpr_gym.params import default_robot
from ucpr_gym.planning.paths.reference import Reference
from ucpr_gym.planning.paths.segments import paper_path
from ucpr_gym.sim import UcprSim
from ucpr_gym.sim.run import run_feedforward


@pytest.fixture(scope="module")
def sim():
    s = UcprSim()
    yield s
    s.close()


def test_static_equilibrium_at_random_poses(sim, report):
    """Start 5 mm off the commanded equilibrium, settle, compare with the 3x3 solve."""
    robot = sim.robot
    rng = np.random.default_rng(3)
    poses = sample_feasible_positions(robot, rng, 40, z_range_m=(0.15, 0.35), margin_n=3.0)
    worst, tested = 0.0, 0
    for p in poses:
        if tested == 25:
            break
        mast_a = rng.uniform(-0.2, 0.2, 3)
        mast_h = rng.uniform(-0.1, 0.1, 3)
        q = make_q(p, mast_a, mast_h)
        if np.any(solve_tensions(robot, q, np.zeros(9)) < 3.0):
            continue
        start = sim.reset(p_m=p, mast_angle_rad=mast_a, mast_height_m=mast_h)
        cmd = start.rest_length_m
        sim.reset(p_m=p + rng.normal(0, 0.003, 3), mast_angle_rad=mast_a, mast_height_m=mast_h)
        sim.step(cmd, n_substeps=3000)
        st = sim.state()
        assert np.linalg.norm(st.v_m_s) < 1e-4
        model = solve_tensions(robot, st.q, np.zeros(9))
        rel = np.max(np.abs(st.tension_n - model) / model)
        worst = max(worst, rel)
        tested += 1
        # the settled position is where the commanded rest lengths put it
        assert np.linalg.norm(st.p_m - p) < 2e-4
    report(f"static equilibrium at {tested} poses: worst relative tension error {worst:.2e}")
    assert tested >= 20
    assert worst < 0.01


@pytest.fixture(scope="module")
def loops():
    robot = default_robot()
    out = {}
    for method in ("quintic", "unplanned"):
        ex = FeedforwardExecutor(robot, Reference(paper_path(), method, 1.0))
        with UcprSim(robot) as s:
            out[method] = run_feedforward(s, ex, 0.005)
    return out


def test_quintic_loop_tracks_reference(loops, report):
    tr = loops["quintic"]
    late = tr.t_s >= 1.0
    err = np.linalg.norm(tr.p_m - tr.p_ref_m, axis=1)[late]
    rel = (np.abs(tr.tension_n - tr.tension_model_n) / tr.tension_model_n)[late]
    report(
        f"quintic speed 1: max tracking error {err.max() * 1e3:.4f} mm, "
        f"max tension error {rel.max() * 100:.4f} %"
    )
    assert err.max() < 2e-5  # measured 5.5e-6 m
    assert rel.max() < 1e-4  # measured 2.7e-5
    assert not tr.slack_periods.any() and not tr.overload_periods.any()


def _transients(tr) -> tuple[float, float]:
    dt = np.diff(tr.t_s)[:, None]
    rate = np.abs(np.diff(tr.tension_n, axis=0) / dt).max()
    dev = np.abs(tr.tension_n - tr.tension_model_n).max()
    return float(rate), float(dev)


def test_unplanned_loop_has_sharper_tension_transients(loops, report):
    rate_q, dev_q = _transients(loops["quintic"])
    rate_u, dev_u = _transients(loops["unplanned"])
    report(
        f"max |dT/dt|: unplanned {rate_u:.1f} N/s vs quintic {rate_q:.2f} N/s; "
        f"max |T - Tm|: unplanned {dev_u:.3f} N vs quintic {dev_q:.4f} N"
    )
    assert rate_u > 100 * rate_q
    assert dev_u > 100 * dev_q


def test_masts_follow_targets_within_limits(sim, report):
    robot = sim.robot
    m = robot.mast
    sim.reset(p_m=(0.0, 0.0, 0.25))
    target_a = np.array([0.2, -0.15, 0.05])
    target_h = np.array([0.1, -0.05, 0.0])
    cmd = sim.state().rest_length_m
    max_rate_a = max_rate_h = 0.0
    for _ in range(300):  # 3 s
        sim.step(cmd, target_a, target_h, n_substeps=10)
        st = sim.state()
        max_rate_a = max(max_rate_a, np.abs(st.mast_angle_rate_rad_s).max())
        max_rate_h = max(max_rate_h, np.abs(st.mast_height_rate_m_s).max())
        assert np.all(np.abs(st.mast_torque_n_m) <= m.torque_max_n_m + 1e-6)
        assert np.all(np.abs(st.mast_force_n) <= m.force_max_n + 1e-6)
        # the pulley is where the mast joints put it
        assert np.allclose(sim.pulley_positions_bullet(), st.pulley_m, atol=1e-6)
        assert np.allclose(st.pulley_m, anchor_points(robot, st.q), atol=1e-12)
    st = sim.state()
    report(
        f"mast errors: angle {np.abs(st.mast_angle_rad - target_a).max():.2e} rad, "
        f"height {np.abs(st.mast_height_m - target_h).max():.2e} m; "
        f"peak rates {max_rate_a:.4f} rad/s, {max_rate_h:.4f} m/s"
    )
    assert np.allclose(st.mast_angle_rad, target_a, atol=1e-6)
    assert np.allclose(st.mast_height_m, target_h, atol=1e-6)
    assert max_rate_a <= m.angle_rate_max_rad_s * 1.02
    assert max_rate_h <= m.height_rate_max_m_s * 1.02


def test_mast_efforts_match_model_quasi_static(sim, report):
    robot = sim.robot
    worst_t = worst_f = 0.0
    for a, h in (((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)), ((0.3, -0.2, 0.1), (0.1, -0.1, 0.05))):
        sim.reset(p_m=(0.03, -0.02, 0.25), mast_angle_rad=a, mast_height_m=h)
        cmd = sim.state().rest_length_m
        sim.step(cmd, n_substeps=200)
        st = sim.state()
        model = inverse_dynamics(robot, st.q, np.zeros(9))
        worst_t = max(worst_t, np.abs(st.mast_torque_n_m - model.mast_torques_n_m).max())
        worst_f = max(worst_f, np.abs(st.mast_force_n - model.mast_forces_n).max())
    # moving masts: compare with eq. 19 at the accelerations of each checked substep
    sim.reset(p_m=(0.0, 0.0, 0.25))
    cmd = sim.state().rest_length_m
    dt = sim.params.physics_dt_s
    sim.step(cmd, (0.1, 0.1, 0.1), (0.02, 0.02, 0.02), n_substeps=1)
    for _ in range(60):
        sim.step(cmd, n_substeps=19)
        st0 = sim.state()
        sim.step(cmd)
        st1 = sim.state()
        qd0 = np.r_[st0.v_m_s, st0.mast_angle_rate_rad_s, st0.mast_height_rate_m_s]
        qd1 = np.r_[st1.v_m_s, st1.mast_angle_rate_rad_s, st1.mast_height_rate_m_s]
        model = inverse_dynamics(robot, st0.q, (qd1 - qd0) / dt)
        assert np.allclose(model.tensions_n, st0.tension_n, rtol=1e-6)
        worst_t = max(worst_t, np.abs(st1.mast_torque_n_m - model.mast_torques_n_m).max())
        worst_f = max(worst_f, np.abs(st1.mast_force_n - model.mast_forces_n).max())
    report(f"mast efforts vs model: torque {worst_t:.2e} N m, force {worst_f:.2e} N")
    assert worst_t < 1e-3  # N m (rail torques up to ~10 N m while accelerating)
    assert worst_f < 1e-2  # N (of ~200 N)


def test_slack_cable_has_zero_tension_and_overload_is_reported(sim, report):
    st = sim.reset(p_m=(0.0, 0.0, 0.3))
    span = st.cable_length_m
    cmd = st.rest_length_m.copy()
    cmd[0] = span[0] + 0.5  # much longer than its span, wherever the end-effector swings
    ev = sim.step(cmd, n_substeps=500)
    st = sim.state()
    report(f"slack cable tension {st.tension_n[0]!r} N; others {st.tension_n[1:]}")
    assert st.tension_n[0] == 0.0 and ev.slack[0] and ev.tension_min_n[0] == 0.0
    # a 40 kg payload needs ~217 N per cable: overload (T_max = 200 N)
    robot = sim.robot
    heavy = robot.replace(end_effector_mass_kg=40.0)
    st = sim.reset(p_m=(0.0, 0.0, 0.3), robot=heavy)
    ev = sim.step(st.rest_length_m, n_substeps=20)
    report(f"overload: max tensions {ev.tension_max_n} N")
    assert ev.overload.all() and not ev.slack.any()
    assert np.all(ev.tension_max_n > robot.cable.tension_max_n)
    sim.reset(robot=robot)

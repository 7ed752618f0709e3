"""Time-optimal timing (toppra): feasible at 1 kHz, optimal (2 % faster fails), faster than
every uniform-speed planner, bad input, smoothing."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

pytest.importorskip("toppra")

from tests.cli_checks import usage_error
from ucpr_gym.cli import main  # noqa: E402
from ucpr_gym.model.dynamics import solve_tensions  # noqa: E402
from ucpr_gym.model.kinematics import make_q  # noqa: E402
from ucpr_gym.params import default_robot  # noqa: E402
from ucpr_gym.planning.paths.deviation import max_deviation  # noqa: E402
from ucpr_gym.planning.paths.reference import Reference  # noqa: E402
from ucpr_gym.planning.paths.segments import paper_path, path_from_dict  # noqa: E402
from ucpr_gym.planning.paths.speed_limit import uniform_speed_limit  # noqa: E402
from ucpr_gym.planning.timing.feasibility import (  # noqa: E402
    PlanInfeasibleError,
    check_feasibility,
    feasibility,
    max_tension_rate,
)
from ucpr_gym.planning.timing.topp import time_optimal  # noqa: E402
from ucpr_gym.planning.timing.topp_constraints import (  # noqa: E402
    ToppInfeasibleError,
    ToppLimits,
    grid_rows,
)
from ucpr_gym.planning.timing.topp_smooth import smooth  # noqa: E402

MARGIN = 0.5


@pytest.fixture(scope="module")
def plan():
    return time_optimal(paper_path(), default_robot(), ToppLimits(MARGIN))


def _check_1khz(reference, robot, margin=0.0):
    vt = reference.scaled_path.vertex_times_s
    t = np.union1d(reference.times(1e-3), vt)
    p, v, a, _ = reference.sample(t)
    return feasibility(robot, t, p, v, a, vt, tension_margin_n=margin), (t, p, v, a)


def test_meets_every_limit_at_1khz_and_2_percent_faster_fails(plan, robot):
    res, (t, p, v, a) = _check_1khz(plan, robot, MARGIN)
    assert 1.0 <= res.speed_factor < 1.005  # feasible, and at the limit somewhere
    tensions = solve_tensions(robot, make_q(p), np.concatenate([a, np.zeros_like(a)] * 2, 1)[:, :9])
    assert tensions.min() >= robot.cable.tension_min_n + MARGIN - 1e-6
    assert tensions.max() <= robot.cable.tension_max_n
    check_feasibility(plan, robot)
    with pytest.raises(PlanInfeasibleError) as err:
        check_feasibility(plan.at_speed(1.02), robot)
    assert err.value.quantity in ("winch speed", "winch acceleration", "cable tension")
    # rest at the start, the end and every corner; continuous velocity everywhere else
    np.testing.assert_allclose(
        plan.sample(plan.scaled_path.vertex_times_s[[0, 1, 2, 4, 5, 6]])[1], 0.0, atol=1e-9
    )
    assert np.abs(np.diff(v, axis=0)).max() < 0.02  # m/s per ms


def test_follows_the_given_path_exactly(plan):
    assert max_deviation(plan).max_m < 1e-9
    p = plan.sample(plan.scaled_path.vertex_times_s)[0]
    np.testing.assert_allclose(p, paper_path().vertices_m, atol=1e-12)


def test_tension_rows_equal_inverse_dynamics(plan, robot, rng):
    # grid_rows' affine tension a u + b x + c equals inverse dynamics of the sampled motion
    t = rng.uniform(0.01, plan.duration_s - 0.01, 50)
    s, sd, sdd, _ = plan.path_state(t)
    a_rows, b_rows, c_rows, _, _ = grid_rows(robot, plan.apath, s, plan.limits)
    affine = a_rows[:, :3] * sdd[:, None] + b_rows[:, :3] * sd[:, None] ** 2 + c_rows[:, :3]
    p, _, acc, _ = plan.sample(t)
    qdd = np.zeros((len(t), 9))
    qdd[:, :3] = acc
    np.testing.assert_allclose(affine, solve_tensions(robot, make_q(p), qdd), rtol=1e-9, atol=1e-9)


def test_faster_than_every_uniform_planner_and_grid_converged(plan, robot):
    path = paper_path()
    for method in ("quintic", "cycloid", "double_s"):
        lo = uniform_speed_limit(path, method, robot, iters=25)
        assert plan.duration_s < 0.7 * path.duration_s / lo  # >= 30 % shorter
    assert plan.duration_s < path.duration_s / 40
    fine = time_optimal(path, robot, ToppLimits(MARGIN), n_grid=4000)
    assert fine.duration_s == pytest.approx(plan.duration_s, rel=5e-3)


def test_active_constraints_cover_the_plan(plan):
    runs = plan.active_constraints()
    assert runs[0][0] == 0.0 and runs[-1][1] == pytest.approx(plan.duration_s)
    names = {n for *_, n in runs}
    assert names <= {"T_min", "T_max", "winch accel", "winch speed", "none"}
    busy = sum(b - a for a, b, n in runs if n != "none")
    assert busy > 0.8 * plan.duration_s  # time-optimal: some limit is active most of the time


def test_end_effector_limits(robot):
    lim = ToppLimits(MARGIN, ee_speed_max_m_s=0.2, ee_accel_max_m_s2=1.0)
    slow = time_optimal(paper_path(), robot, lim, n_grid=1000)
    _, v, a, _ = slow.sample(slow.times(1e-3))
    assert np.linalg.norm(v, axis=1).max() <= 0.2 * (1 + 1e-6)
    assert np.abs(a).max() <= 1.0 * (1 + 1e-3)
    assert np.linalg.norm(v, axis=1).max() > 0.19
    assert {n for *_, n in slow.active_constraints()} >= {"EE speed", "EE accel"}


def test_smoothing_bounds_the_tension_rate_at_a_cost(plan, robot):
    rate_opt, _ = max_tension_rate(plan, robot)
    sm = smooth(plan, 0.05)
    rate_sm, _ = max_tension_rate(sm, robot)
    assert rate_sm < rate_opt / 20
    quintic_min = Reference(paper_path(), "quintic", 31.9)
    assert rate_sm < max_tension_rate(quintic_min, robot)[0]  # gentler than the quintic ...
    assert plan.duration_s < sm.duration_s < quintic_min.duration_s  # ... and still faster
    res, _ = _check_1khz(sm, robot, MARGIN)
    assert res.feasible
    np.testing.assert_allclose(sm.sample(np.array([sm.duration_s]))[0], [[0, 0, 0.3]], atol=1e-9)


def test_no_feasible_timing_names_the_place(robot):
    far = path_from_dict(
        {
            "start_m": [0.0, 0.0, 0.3],
            "segments": [
                {"type": "line", "to_m": [0.1, 0.0, 0.3], "duration_s": 1.0},
                {"type": "line", "to_m": [0.45, 0.0, 0.3], "duration_s": 1.0},
            ],
        }
    )
    with pytest.raises(ToppInfeasibleError, match="no feasible timing.*segment 2") as err:
        time_optimal(far, robot, n_grid=200)
    assert err.value.segment == 2 and 0.1 < err.value.s_m <= 0.45
    assert err.value.point_m[0] > 0.2


@pytest.mark.parametrize("kwargs", [{"tension_margin_n": 0.0}, {"ee_speed_max_m_s": -1.0}])
def test_bad_limits(kwargs):
    with pytest.raises(ValueError, match="must be a finite number > 0"):
        ToppLimits(**kwargs)


def _bad(tmp_path, capsys, argv):
    return usage_error(tmp_path, capsys, ["plan", "--method", "topp", *argv])


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--tension-margin-n", "0"], "--tension-margin-n"),
        (["--ee-speed-max", "-1"], "--ee-speed-max"),
        (["--ee-accel-max", "0"], "--ee-accel-max"),
        (["--smooth-s", "0"], "--smooth-s"),
        (["--grid", "5"], "--grid must be an integer >= 10"),
        (["--speed", "1.05"], "infeasible"),
    ],
)
def test_cli_bad_input(tmp_path, capsys, argv, match):
    assert match in _bad(tmp_path, capsys, argv)


def test_cli_no_feasible_timing(tmp_path, capsys):
    pfile = tmp_path / "far.yaml"
    pfile.write_text(
        yaml.safe_dump(
            {
                "start_m": [0.0, 0.0, 0.3],
                "segments": [{"type": "line", "to_m": [0.45, 0.0, 0.3], "duration_s": 1.0}],
            }
        )
    )
    err = _bad(tmp_path, capsys, ["--path", str(pfile), "--grid", "200"])
    assert "no feasible timing" in err and "segment 1" in err


def test_cli_topp_csv_and_meta(tmp_path, capsys, plan):
    out, png = tmp_path / "topp.csv", tmp_path / "topp.png"
    argv = ["plan", "--method", "topp", "--dt", "0.001", "--out", str(out), "--plot", str(png)]
    assert main(argv) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = capsys.readouterr().out
    assert "time-optimal duration" in text and "active:" in text
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data.shape[1] == 16 and data[-1, 0] == pytest.approx(plan.duration_s)
    meta = json.loads((tmp_path / "topp.meta.json").read_text())
    assert meta["topp"]["optimal_duration_s"] == pytest.approx(plan.duration_s)
    assert sum(meta["topp"]["active_time_s"].values()) == pytest.approx(plan.duration_s)
    assert data[:, 13:16].min() >= default_robot().cable.tension_min_n + MARGIN - 1e-6


def test_reference_topp_is_a_fraction_of_the_optimal_speed(plan, robot, rng):
    half = Reference(paper_path(), "topp", 0.5, robot=robot)
    assert half.duration_s == pytest.approx(2 * plan.duration_s, rel=1e-12)
    assert half.axis_segments(0) == ()
    t = rng.uniform(0, half.duration_s, 20)
    for got, want in zip(half.sample(t), plan.at_speed(0.5).sample(t), strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    _, v, a, _ = half.sample(t)
    _, v1, a1, _ = plan.sample(t / 2)
    np.testing.assert_allclose(v, 0.5 * v1, atol=1e-12)
    np.testing.assert_allclose(a, 0.25 * a1, atol=1e-12)
    check_feasibility(half, robot)
    assert Reference(paper_path(), "topp", 0.5).duration_s == pytest.approx(half.duration_s)
    smoothed = Reference(paper_path(), "topp", 1.0, topp_smooth_s=0.05)
    assert smoothed.duration_s > plan.duration_s
    with pytest.raises(ValueError, match="topp_smooth_s"):
        Reference(paper_path(), "topp", 1.0, topp_smooth_s=-1.0)

"""Paths kept as given (axis-extremum knots, deviation) and every actuator checked."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import yaml

from tests.cli_checks import usage_error
from ucpr_gym.cli import main
from ucpr_gym.config_io import config_path
from ucpr_gym.model.kinematics import cable_lengths, make_q
from ucpr_gym.planning.paths.deviation import (
    DeviationError,
    check_deviation,
    distance_to_path_m,
    max_deviation,
)
from ucpr_gym.planning.paths.reference import Reference
from ucpr_gym.planning.paths.segments import paper_path, path_from_dict
from ucpr_gym.planning.paths.speed_limit import uniform_speed_limit
from ucpr_gym.planning.timing.feasibility import (
    MastMotion,
    PlanInfeasibleError,
    cable_rates,
    check_feasibility,
)

HALF_CIRCLE = {
    "name": "half",
    "start_m": [0.1, 0.0, 0.25],
    "segments": [
        {
            "type": "arc",
            "to_m": [-0.1, 0.0, 0.25],
            "center_m": [0.0, 0.0, 0.25],
            "axis": [0, 0, 1],
            "duration_s": 20.0,
        }
    ],
}


def _slow_winch(robot, rate=0.05):
    return robot.replace(winch=dataclasses.replace(robot.winch, rate_max_m_s=rate))


def test_half_circle_keeps_its_bulge():
    path = path_from_dict(HALF_CIRCLE)
    assert path.knot_times_s(0).tolist() == [0.0, 20.0]
    assert path.knot_times_s(1).tolist() == pytest.approx([0.0, 10.0, 20.0])  # y extreme
    assert path.knot_times_s(2).tolist() == [0.0, 20.0]
    for method in ("quintic", "cycloid", "double_s"):
        ref = Reference(path, method)
        p = ref.sample(np.array([10.0]))[0][0]
        np.testing.assert_allclose(p, [0.0, 0.1, 0.25], atol=1e-12)
        dev = max_deviation(ref)
        # the straight chord (what was planned without the knot) is 0.1 m from the arc
        assert 0.0 < dev.max_m < 0.015 and dev.segment == 1
    chord = np.array([[0.0, 0.0, 0.25], [0.05, 0.0, 0.25]])
    np.testing.assert_allclose(distance_to_path_m(path, chord), [0.1, 0.05], atol=1e-12)


def test_full_circle_and_tilted_arc_turn_times():
    full = path_from_dict(
        {
            "start_m": [0.1, 0.0, 0.25],
            "segments": [
                {
                    "type": "arc",
                    "to_m": [0.1, 0.0, 0.25],
                    "center_m": [0.0, 0.0, 0.25],
                    "axis": [0, 0, 1],
                    "duration_s": 8.0,
                }
            ],
        }
    )
    assert full.knot_times_s(0).tolist() == pytest.approx([0.0, 4.0, 8.0])
    assert full.knot_times_s(1).tolist() == pytest.approx([0.0, 2.0, 6.0, 8.0])
    assert full.knot_times_s(2).tolist() == [0.0, 8.0]  # z never moves
    # every knot is a zero of the given axis velocity, and the sign changes there
    for axis in (0, 1):
        inner = full.knot_times_s(axis)[1:-1]
        v_before = full.sample(inner - 1e-3)[1][:, axis]
        v_after = full.sample(inner + 1e-3)[1][:, axis]
        assert np.all(v_before * v_after < 0)
        np.testing.assert_allclose(full.sample(inner)[1][:, axis], 0.0, atol=1e-12)


def test_paper_loop_knots_and_deviation_unchanged():
    path = paper_path()
    assert path.knot_times_s(0).tolist() == [0, 10, 20, 60, 70, 80]
    assert path.knot_times_s(1).tolist() == [0, 10, 20, 40, 60, 70, 80]
    dev = max_deviation(Reference(path, "quintic"))
    assert dev.max_m == pytest.approx(6.480e-3, abs=2e-6) and dev.segment == 3
    assert max_deviation(Reference(path, "unplanned")).max_m < 1e-12
    with pytest.raises(DeviationError, match=r"6\.480 mm .* t=29\.170 s \(segment 3\)") as err:
        check_deviation(Reference(path, "quintic"), 0.005)
    assert err.value.deviation.segment == 3 and err.value.limit_m == 0.005


def test_cable_rates_are_derivatives(robot, rng):
    ref = Reference(paper_path(), "quintic", 4.0)
    t = rng.uniform(0.5, 19.5, 40)
    h = 1e-5

    def masts(tt):
        w = 2 * np.pi / 20
        ang = 0.1 * np.sin(w * tt)[:, None] * np.array([1.0, -0.5, 0.3])
        hgt = 0.05 * np.cos(w * tt)[:, None] * np.array([1.0, 0.2, -0.7])
        return ang, hgt, w

    p, v, a, _ = ref.sample(t)
    ang, hgt, w = masts(t)
    motion = MastMotion(
        ang,
        w * 0.1 * np.cos(w * t)[:, None] * np.array([1.0, -0.5, 0.3]),
        -w * w * ang,
        hgt,
        -w * 0.05 * np.sin(w * t)[:, None] * np.array([1.0, 0.2, -0.7]),
        -w * w * hgt,
    )
    length, l_dot, l_ddot = cable_rates(robot, p, v, a, motion)

    def lengths(tt):
        an, hg, _ = masts(tt)
        return cable_lengths(robot, make_q(ref.sample(tt)[0], an, hg))

    np.testing.assert_allclose(length, lengths(t), rtol=1e-12)
    fd1 = (lengths(t + h) - lengths(t - h)) / (2 * h)
    fd2 = (lengths(t + h) - 2 * lengths(t) + lengths(t - h)) / h**2
    np.testing.assert_allclose(l_dot, fd1, atol=1e-8)
    np.testing.assert_allclose(l_ddot, fd2, atol=2e-4)


@pytest.mark.parametrize(
    ("method", "minimum_s", "quantity"),
    [
        ("quintic", 2.50, "cable tension"),
        ("cycloid", 2.65, "winch speed"),
        ("double_s", 2.59, None),
    ],
)
def test_speed_factor_equals_bisected_minimum(robot, method, minimum_s, quantity):
    path = paper_path()
    lo = uniform_speed_limit(path, method, robot)
    res = check_feasibility(Reference(path, method, 8.0), robot)
    assert 8.0 * res.speed_factor == pytest.approx(lo, rel=1e-4)  # 1 kHz grid peaks
    assert path.duration_s / lo == pytest.approx(minimum_s, abs=0.006)
    if quantity:
        assert res.worst.quantity == quantity


def test_slow_winch_fails_with_worst_violation_and_fix(robot):
    slow = _slow_winch(robot)
    ref = Reference(paper_path(), "quintic", 8.0)
    with pytest.raises(PlanInfeasibleError, match="infeasible winch speed") as err:
        check_feasibility(ref, slow)
    e = err.value
    assert e.quantity == "winch speed" and e.unit == "m/s" and e.limit == 0.05
    assert abs(e.value) == pytest.approx(0.1241, abs=5e-4)
    assert e.segment == 6 and 0 < e.time_s < ref.duration_s and e.actuator in (1, 2, 3)
    assert 0.05 / abs(e.value) == pytest.approx(e.speed_factor, rel=1e-9)
    check_feasibility(Reference(paper_path(), "quintic", 8.0 * e.speed_factor * 0.999), slow)
    with pytest.raises(PlanInfeasibleError):
        check_feasibility(Reference(paper_path(), "quintic", 8.0 * e.speed_factor * 1.01), slow)


def test_static_tension_outside_range_has_no_speed(robot):
    far = path_from_dict(
        {
            "start_m": [0.0, 0.0, 0.3],
            "segments": [{"type": "line", "to_m": [0.45, 0.0, 0.3], "duration_s": 10.0}],
        }
    )
    with pytest.raises(PlanInfeasibleError, match="no slower speed is feasible") as err:
        check_feasibility(Reference(far, "quintic"), robot)
    assert err.value.speed_factor == 0.0 and err.value.quantity == "cable tension"


def test_cli_slow_winch_coarse_dt_still_fails(tmp_path, capsys, robot):
    raw = yaml.safe_load(config_path("robot/paper.yaml").read_text())
    raw["winch"]["rate_max_m_s"] = 0.05
    rfile = tmp_path / "slow.yaml"
    rfile.write_text(yaml.safe_dump(raw))
    for dt in ("0.01", "2.5"):  # a 2.5 s output period cannot hide the peak
        err = usage_error(
            tmp_path,
            capsys,
            ["plan", "--method", "quintic", "--speed", "8", "--dt", dt, "--robot", str(rfile)],
        )
        assert "winch speed" in err and "speed factor 0.4029" in err and "--speed 3.2234" in err
        assert "segment 6" in err and "t=" in err


def test_cli_half_circle_deviation_and_meta(tmp_path, capsys):
    pfile = tmp_path / "half.yaml"
    pfile.write_text(yaml.safe_dump(HALF_CIRCLE))
    err = usage_error(
        tmp_path,
        capsys,
        ["plan", "--method", "double_s", "--path", str(pfile), "--max-deviation-m", "0.01"],
    )
    assert "deviates 11.764 mm" in err and "(segment 1)" in err and "t=" in err
    out = tmp_path / "ok.csv"
    assert main(["plan", "--method", "quintic", "--path", str(pfile), "--out", str(out)]) == 0
    msg = capsys.readouterr().out
    assert "max deviation from the given path 6.480 mm" in msg
    meta = json.loads((tmp_path / "ok.meta.json").read_text())
    assert meta["max_deviation_m"] == pytest.approx(6.480e-3, abs=2e-6)
    assert meta["checks"][0]["speed_factor"] == pytest.approx(meta["speed_factor"])
    assert {c["quantity"] for c in meta["checks"]} == {
        "cable tension",
        "winch speed",
        "winch acceleration",
    }


@pytest.mark.parametrize("value", ["0", "-0.01", "nan"])
def test_cli_bad_max_deviation(tmp_path, capsys, value):
    err = usage_error(tmp_path, capsys, ["plan", "--method", "quintic", "--max-deviation-m", value])
    assert "--max-deviation-m" in err

"""Mast set-points from a YAML schedule: the motion law, validation, and `ucpr plan --masts`."""

from __future__ import annotations

import csv

import numpy as np
import pytest
import yaml

from tests.cli_checks import usage_error
from ucpr_gym.cli import main
from ucpr_gym.config_io import ConfigError
from ucpr_gym.masts.setpoints import masts_from_dict
from ucpr_gym.model.dynamics import solve_tensions
from ucpr_gym.model.kinematics import cable_lengths, make_q
from ucpr_gym.planning.paths.reference import Reference
from ucpr_gym.planning.paths.segments import paper_path
from ucpr_gym.planning.paths.table import MAST_COLUMNS, PLAN_COLUMNS

SCHEDULE = {
    "waypoints": [
        {"t_s": 0.0, "angle_rad": [0.0, 0.0, 0.0], "height_m": [0.0, 0.0, 0.0]},
        {"t_s": 40.0, "angle_rad": [0.2, 0.0, -0.1], "height_m": [0.05, 0.0, 0.0]},
        {"t_s": 80.0, "angle_rad": [0.0, 0.0, 0.0], "height_m": [0.0, 0.0, 0.0]},
    ]
}


def test_schedule_hits_waypoints_at_rest_and_rates_are_derivatives(robot, rng):
    sched = masts_from_dict(SCHEDULE, robot)
    m = sched(np.array([0.0, 40.0, 80.0, 90.0]))
    np.testing.assert_allclose(m.angle_rad[1], [0.2, 0.0, -0.1], atol=1e-12)
    np.testing.assert_allclose(m.height_m[1], [0.05, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(m.angle_rad[3], 0.0, atol=1e-12)  # holds after the end
    np.testing.assert_allclose(m.angle_rate_rad_s[:3], 0.0, atol=1e-12)
    t, h = rng.uniform(1, 79, 30), 1e-5
    mp, mm, m0 = sched(t + h), sched(t - h), sched(t)
    np.testing.assert_allclose(
        m0.angle_rate_rad_s, (mp.angle_rad - mm.angle_rad) / (2 * h), atol=1e-8
    )
    np.testing.assert_allclose(
        m0.height_acc_m_s2, (mp.height_rate_m_s - mm.height_rate_m_s) / (2 * h), atol=1e-8
    )
    fast = sched.scaled(4.0)(t / 4)
    np.testing.assert_allclose(fast.angle_rate_rad_s, 4 * m0.angle_rate_rad_s, rtol=1e-9)


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (
            lambda d: d["waypoints"][1].update(angle_rad=[0.7, 0, 0]),
            r"angle_rad\[0\] = 0.7 is outside",
        ),
        (
            lambda d: d["waypoints"][1].update(height_m=[0, -0.3, 0]),
            r"height_m\[1\] = -0.3 is outside",
        ),
        (lambda d: d["waypoints"][2].update(t_s=40.0), "must be later"),
        (lambda d: d["waypoints"][0].update(t_s=-1), "t_s: must be a finite number >= 0"),
        (lambda d: d["waypoints"][0].pop("height_m"), "expected the keys"),
        (lambda d: d.update(extra=1), "single key 'waypoints'"),
    ],
)
def test_bad_schedules(robot, edit, match):
    data = yaml.safe_load(yaml.safe_dump(SCHEDULE))
    edit(data)
    with pytest.raises(ConfigError, match=match):
        masts_from_dict(data, robot)


def test_cli_masts_columns_and_tensions(tmp_path, robot):
    sfile, out = tmp_path / "masts.yaml", tmp_path / "m.csv"
    sfile.write_text(yaml.safe_dump(SCHEDULE))
    argv = ["plan", "--method", "quintic", "--masts", str(sfile), "--dt", "0.5", "--out", str(out)]
    assert main(argv) == 0
    with open(out, newline="") as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == PLAN_COLUMNS + MAST_COLUMNS
    data = np.array(rows[1:], dtype=float)
    k = int(np.flatnonzero(data[:, 0] == 40.0)[0])
    np.testing.assert_allclose(
        data[k, 16:19], np.array(robot.mast_angles_rad) + [0.2, 0, -0.1], atol=1e-8
    )
    sched = masts_from_dict(SCHEDULE, robot)(data[:, 0])
    q = make_q(data[:, 1:4], sched.angle_rad, sched.height_m)
    qdd = np.zeros_like(q)
    qdd[:, :3] = data[:, 7:10]
    np.testing.assert_allclose(data[:, 10:13], cable_lengths(robot, q), rtol=1e-8)
    np.testing.assert_allclose(data[:, 13:16], solve_tensions(robot, q, qdd), rtol=1e-7)
    # moved masts change the tensions (else the columns would be decoration)
    nominal = Reference(paper_path(), "quintic").sample(np.array([40.0]))[0]
    assert not np.allclose(data[k, 13:16], solve_tensions(robot, make_q(nominal), np.zeros((1, 9))))


def test_cli_masts_bad_input(tmp_path, capsys):
    sfile = tmp_path / "masts.yaml"
    sfile.write_text(yaml.safe_dump(SCHEDULE))
    base = ["plan", "--method", "quintic", "--masts", str(sfile)]
    err = usage_error(tmp_path, capsys, [*base, "--speed", "25"])  # the height drive is too slow
    assert "infeasible mast height rate: mast 1" in err and "speed factor" in err
    err = usage_error(tmp_path, capsys, ["plan", "--method", "topp", "--masts", str(sfile)])
    assert "--masts" in err and "topp" in err
    err = usage_error(tmp_path, capsys, [*base, "--obstacles", str(sfile)])
    assert "either --masts or --obstacles" in err
    bad = yaml.safe_load(yaml.safe_dump(SCHEDULE))
    bad["waypoints"][1]["angle_rad"] = [0.0, 0.9, 0.0]
    sfile.write_text(yaml.safe_dump(bad))
    assert "outside the mast travel" in usage_error(tmp_path, capsys, base)
    late = yaml.safe_load(yaml.safe_dump(SCHEDULE))
    late["waypoints"][2]["t_s"] = 90.0
    sfile.write_text(yaml.safe_dump(late))
    assert "after the end of the path" in usage_error(tmp_path, capsys, base)


def test_cli_obstacles_let_the_mast_planner_clear_the_cables(tmp_path, capsys, robot):
    ofile, out = tmp_path / "obst.yaml", tmp_path / "o.csv"
    # fixed masts: cable 2 passes through this ball during the loop
    ofile.write_text(
        yaml.safe_dump(
            {"obstacles": [{"type": "sphere", "center_m": [-0.2, 0.25, 0.45], "radius_m": 0.03}]}
        )
    )
    argv = ["plan", "--method", "quintic", "--speed", "4", "--obstacles", str(ofile)]
    assert main([*argv, "--dt", "0.05", "--out", str(out)]) == 0
    assert "smallest cable-obstacle clearance" in capsys.readouterr().out
    with open(out, newline="") as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == PLAN_COLUMNS + MAST_COLUMNS
    data = np.array(rows[1:], dtype=float)
    moved = np.abs(data[:, 16:19] - np.array(robot.mast_angles_rad)).max(axis=0)
    assert moved[1] > 0.1  # mast 2 turned out of the way
    travel = robot.mast.angle_travel_rad
    assert np.all(np.abs(data[:, 16:19] - np.array(robot.mast_angles_rad)) <= travel[1] + 1e-9)
    wall = tmp_path / "wall.yaml"  # a plate across every cable cannot be avoided
    wall.write_text(
        yaml.safe_dump(
            {
                "obstacles": [
                    {"type": "box", "center_m": [0.0, 0.0, 0.5], "half_extents_m": [0.6, 0.6, 0.02]}
                ]
            }
        )
    )
    err = usage_error(tmp_path, capsys, ["plan", "--method", "quintic", "--obstacles", str(wall)])
    assert "could not keep the cables clear" in err
    assert "--obstacles" in usage_error(
        tmp_path, capsys, ["plan", "--method", "topp", "--obstacles", str(ofile)]
    )

"""`ucpr plan` end to end and every bad input: one line on stderr, exit 2, no partial output."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from ucpr_gym.cli import main
from ucpr_gym.config_io import config_path
from ucpr_gym.planning.paths.reference import Reference
from ucpr_gym.planning.paths.segments import paper_path
from ucpr_gym.planning.paths.table import PLAN_COLUMNS


def _read(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)


@pytest.mark.parametrize("method", ["unplanned", "quintic", "cycloid", "double_s"])
def test_plan_csv(tmp_path, method, capsys):
    out = tmp_path / "plan.csv"
    assert main(["plan", "--method", method, "--dt", "0.05", "--out", str(out)]) == 0
    header, data = _read(out)
    assert tuple(header) == PLAN_COLUMNS
    assert data.shape == (1601, 16)
    ref = Reference(paper_path(), method)
    np.testing.assert_allclose(data[:, 1:4], ref.sample(data[:, 0])[0], atol=1e-9)
    assert data[:, 13:16].min() > 1.0  # tensions positive (N)
    assert "wrote" in capsys.readouterr().out


def test_plan_units_speed_and_plot(tmp_path):
    out_m, out_mm, png = tmp_path / "m.csv", tmp_path / "mm.csv", tmp_path / "p.png"
    assert main(["plan", "--method", "quintic", "--speed", "4", "--out", str(out_m)]) == 0
    assert (
        main(
            [
                "plan",
                "--method",
                "quintic",
                "--speed",
                "4",
                "--units",
                "mm",
                "--out",
                str(out_mm),
                "--plot",
                str(png),
            ]
        )
        == 0
    )
    _, m = _read(out_m)
    _, mm = _read(out_mm)
    assert m[-1, 0] == pytest.approx(20.0)
    np.testing.assert_allclose(mm[:, 1:13], 1000 * m[:, 1:13], rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(mm[:, 13:], m[:, 13:], rtol=1e-8)  # tensions stay in N
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _bad(tmp_path, capsys, argv):
    out = tmp_path / "out.csv"
    argv = [a.replace("OUT", str(out)) for a in argv]
    with pytest.raises(SystemExit) as exc:
        sys.exit(main(argv))
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err and "\n" not in err and "Traceback" not in err, err
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out")]  # no temp left
    return err


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["plan", "--method", "linear", "--out", "OUT"], "invalid choice: 'linear'"),
        (["plan", "--method", "quintic", "--units", "km", "--out", "OUT"], "invalid choice"),
        (["plan", "--method", "quintic", "--dt", "0", "--out", "OUT"], "expected a finite number"),
        (["plan", "--method", "quintic", "--dt", "abc", "--out", "OUT"], "expected a number"),
        (["plan", "--method", "quintic", "--dt", "nan", "--out", "OUT"], "expected a finite"),
        (["plan", "--method", "quintic", "--speed", "-1", "--out", "OUT"], "--speed"),
        (["plan", "--method", "quintic"], "--out"),
        (
            ["plan", "--method", "quintic", "--path", "/nonexistent.yaml", "--out", "OUT"],
            "no such file",
        ),
        (
            ["plan", "--method", "quintic", "--robot", "/nonexistent.yaml", "--out", "OUT"],
            "no such file",
        ),
        (["plan", "--method", "quintic", "--out", "/nonexistent-dir/x.csv"], "does not exist"),
    ],
)
def test_bad_input(tmp_path, capsys, argv, match):
    assert match in _bad(tmp_path, capsys, argv)


def test_bad_yaml_and_invalid_robot(tmp_path, capsys):
    broken = tmp_path / "broken.yaml"
    broken.write_text("segments: [\n")
    assert "invalid YAML" in _bad(
        tmp_path, capsys, ["plan", "--method", "quintic", "--path", str(broken), "--out", "OUT"]
    )
    raw = yaml.safe_load(config_path("robot/paper.yaml").read_text())
    raw["mass"]["end_effector_mass_kg"] = 0
    robot = tmp_path / "robot.yaml"
    robot.write_text(yaml.safe_dump(raw))
    err = _bad(
        tmp_path, capsys, ["plan", "--method", "quintic", "--robot", str(robot), "--out", "OUT"]
    )
    assert "mass.end_effector_mass_kg: must be > 0" in err and str(robot) in err


def test_plan_needing_negative_tension(tmp_path, capsys):
    # The paper loop 40x faster: Z drops 0.1 m in 0.25 s, faster than free fall allows.
    err = _bad(
        tmp_path,
        capsys,
        [
            "plan",
            "--method",
            "quintic",
            "--speed",
            "40",
            "--dt",
            "0.001",
            "--out",
            "OUT",
            "--plot",
            str(tmp_path / "out.png"),
        ],
    )
    assert "infeasible cable tension" in err and "below T_min" in err
    assert not (tmp_path / "out.png").exists()


def test_console_script_runs(tmp_path):
    out = tmp_path / "c.csv"
    script = Path(sys.executable).with_name("ucpr")  # installed by `pip install -e .`
    assert script.exists(), "the `ucpr` console script is not installed next to python"
    res = subprocess.run(
        [str(script), "plan", "--method", "cycloid", "--out", str(out)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert res.returncode == 0, res.stderr
    assert out.exists()
    bad = subprocess.run(
        [str(script), "plan", "--method", "cycloid", "--dt", "-1", "--out", str(out)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    help_ = subprocess.run(
        [sys.executable, "-m", "ucpr_gym.cli", "plan", "--help"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert help_.returncode == 0 and "--method" in help_.stdout

"""`make demo`'s job end to end with a tiny budget, into tmp_path."""

from __future__ import annotations

import pytest

from agents.demo import main, planning_report, run_planning
from ucpr_gym.params import default_robot
from ucpr_gym.planning.paths import paper_path


def test_planning_part_writes_every_planner(tmp_path, capsys):
    report = run_planning(tmp_path, dt_s=0.05)
    for method in ("unplanned", "quintic", "cycloid", "double_s"):
        assert (tmp_path / f"plan_{method}.csv").stat().st_size > 0
        assert (tmp_path / f"plan_{method}.png").read_bytes()[:4] == b"\x89PNG"
    assert report == (tmp_path / "report.md").read_text()
    assert "| quintic | x | 20–60 | -200.0 | 9.375 (40.00)" in report  # 15/8 · 0.2 m / 40 s
    assert "| P0 | 0, 0, 300 | 16.273 | 16.273 | 16.273 |" in report


def test_planning_report_speed_scales_peaks():
    fast = planning_report(default_robot(), paper_path(), speed=2.0)
    assert "| quintic | x | 10–30 | -200.0 | 18.750 (20.00)" in fast


def test_demo_train_evaluate_report(tmp_path, capsys):
    assert (
        main(
            [
                "--out",
                str(tmp_path),
                "-n",
                "256",
                "--episodes",
                "2",
                "--eval-freq",
                "0",
                "--dt",
                "0.1",
            ]
        )
        == 0
    )
    report = (tmp_path / "report.md").read_text()
    assert "| zero | 2 |" in report and "| pid | 2 |" in report and "ppo:" in report
    assert (tmp_path / "train" / "ppo" / "UCPR-v0_1" / "model.zip").is_file()
    assert (tmp_path / "eval" / "cables.png").is_file()
    assert "report:" in capsys.readouterr().out


def test_demo_bad_flag(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["-n", "0"])
    assert exc.value.code == 2
    assert "expected an integer > 0" in capsys.readouterr().err

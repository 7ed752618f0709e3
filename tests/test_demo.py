"""`make demo`'s job end to end with a tiny budget, into tmp_path."""

from __future__ import annotations

import shlex
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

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
    argv = ["--out", str(tmp_path), "-n", "256", "--episodes", "2", "--eval-freq", "0"]
    argv += ["--dt", "0.1"]
    assert main(argv) == 0
    report = (tmp_path / "report.md").read_text()
    assert "| zero | 2 |" in report and "| integral | 2 |" in report and "ppo:" in report
    run = tmp_path / "train" / "ppo" / "UCPR-v0_1"
    assert (run / "model.zip").is_file()
    # the command that ran, and the steps PPO really took (whole rollouts of 512 x 4 envs)
    assert (run / "command.txt").read_text() == shlex.join(["ucpr", "demo", *argv]) + "\n"
    cfg = yaml.safe_load((run / "config.yml").read_text())
    assert (cfg["n_timesteps"], cfg["n_timesteps_trained"]) == (256, 2048)
    assert "for 2048 steps" in report
    assert (tmp_path / "eval" / "cables.png").is_file()
    assert "report:" in capsys.readouterr().out


def test_demo_bad_flag(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["-n", "0"])
    assert exc.value.code == 2
    assert "expected an integer > 0" in capsys.readouterr().err


@pytest.mark.skipif(shutil.which("make") is None, reason="needs make")
def test_make_demo_passes_the_budget(tmp_path):
    repo = Path(__file__).resolve().parents[1]
    out = subprocess.run(
        ["make", "-n", "-C", str(repo), "demo", "DEMO_STEPS=3000", "DEMO_EPISODES=3"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.splitlines()
    line = next(x for x in out if "agents.demo" in x)
    assert shlex.split(line)[-4:] == ["-n", "3000", "--episodes", "3"]
    plain = subprocess.run(
        ["make", "-n", "-C", str(repo), "demo"], capture_output=True, text=True, check=True
    ).stdout
    assert "-n " not in next(x for x in plain.splitlines() if "agents.demo" in x)

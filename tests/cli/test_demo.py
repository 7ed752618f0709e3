"""`make demo`'s job end to end with a tiny budget, into tmp_path."""

from __future__ import annotations

import shlex
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

from agents.demo import main, planning_report, run_planning
from ucpr_gym.cli import demo as demo_cli
from ucpr_gym.errors import UcprDeprecationWarning
from ucpr_gym.evaluation.pretrained import list_pretrained
from ucpr_gym.params import default_robot
from ucpr_gym.planning.paths.segments import paper_path
from ucpr_gym.training.demo import DEMO_CONFIGS, demo_timesteps, mean_rms_mm, verdict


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


def test_demo_train_evaluate_report(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = ["--out", "demo", "-n", "256", "--episodes", "2", "--eval-freq", "0", "--dt", "0.1"]
    argv += ["--no-progress"]
    assert main(argv, prog="python -m agents.demo") == 0
    out = tmp_path / "demo"
    report = (out / "report.md").read_text()
    assert "| zero | 2 |" in report and "| integral | 2 |" in report and "ppo:" in report
    if "UCPR-v0" in list_pretrained():  # the shipped agent's row next to the learned one
        assert "| pretrained:UCPR-v0 | 2 |" in report
    run = out / "train" / "ppo" / "UCPR-v0_1"
    assert (run / "model.zip").is_file()
    # the job's command, and the train command that reproduces its training run
    demo_cmd = shlex.join(["python", "-m", "agents.demo", *argv])
    assert (out / "command.txt").read_text() == demo_cmd + "\n"
    comment, train_cmd = (run / "command.txt").read_text().splitlines()
    assert comment == f"# run by: {demo_cmd}"
    train_argv = shlex.split(train_cmd)
    assert train_argv[:3] == ["python", "-m", "agents.train"]
    assert train_argv[train_argv.index("--config") + 1] == str(DEMO_CONFIGS["ppo"])
    assert train_argv[train_argv.index("--vec-env") + 1] == "native"
    assert train_argv[train_argv.index("-f") + 1] == "demo/train"
    cfg = yaml.safe_load((run / "config.yml").read_text())
    # the batched backend and the demo config; PPO took whole rollouts of 512 x 16 envs
    assert cfg["vec_env"] == "native" and cfg["config"] == str(DEMO_CONFIGS["ppo"])
    n_steps = cfg["hyperparams"]["n_steps"] * cfg["n_envs"]
    assert (cfg["n_timesteps"], cfg["n_timesteps_trained"]) == (256, n_steps)
    assert f"for {n_steps} steps on the native backend" in report
    assert "the `integral` baseline: RMS error" in report
    assert (out / "eval" / "cables.png").is_file()
    captured = capsys.readouterr()
    printed = captured.out
    assert "report: demo/report.md" in printed and "baseline: RMS error" in printed
    assert "episode/s" not in captured.err and "100%" not in captured.err  # --no-progress
    # the train command asks for the training run's settings
    from ucpr_gym.cli.train import build_parser

    ns = build_parser().parse_args(train_argv[3:])
    assert (ns.env, ns.algo, ns.seed, ns.vec_env) == ("UCPR-v0", "ppo", 0, "native")
    assert (ns.n_timesteps, ns.eval_freq, ns.eval_episodes) == (256, 0, cfg["eval_episodes"])
    assert str(ns.config) == cfg["config"]
    assert ns.log_folder / "ppo" / run.name == run.relative_to(tmp_path)


def test_demo_verdict_and_rms(tmp_path):
    csv = tmp_path / "episodes.csv"
    rows = ["policy,rms_error_m", "ppo:UCPR-v0_1,0.0003", "ppo:UCPR-v0_1,0.0005"]
    rows += ["integral,0.0005", "integral,0.0003", "integral,0.0004", "cascade,0.0002"]
    csv.write_text("\n".join(rows) + "\n")
    rms = mean_rms_mm(csv)
    assert list(rms) == ["ppo:UCPR-v0_1", "integral", "cascade"]
    assert rms["ppo:UCPR-v0_1"] == pytest.approx(0.4) and rms["cascade"] == pytest.approx(0.2)
    assert verdict({"a": 0.3, "integral": 0.4}, "a") == (
        "The learned agent `a` beats the `integral` baseline: RMS error 0.300 mm vs 0.400 mm "
        "(25 % lower)."
    )
    assert "`a` does not beat the `cascade` baseline" in verdict(
        {"a": 0.3, "cascade": 0.2}, "a", "cascade"
    )


def test_demo_budget_is_the_demo_config():
    raw = yaml.safe_load(DEMO_CONFIGS["ppo"].read_text())
    assert demo_timesteps("ppo") == raw["UCPR-v0"]["n_timesteps"]
    assert demo_timesteps("sac") == 60_000


@pytest.mark.parametrize(
    ("flags", "deprecated", "progress"),
    [
        ([], False, True),
        (["--no-progress"], False, False),
        (["--progress"], True, True),
    ],
)
def test_demo_shows_progress_by_default_and_progress_is_a_deprecated_no_op(
    monkeypatch, recwarn, flags, deprecated, progress
):
    seen = []
    monkeypatch.setattr(demo_cli, "require_extra", lambda *a, **k: None)
    monkeypatch.setattr(demo_cli, "run", lambda args: seen.append(args) or 0)
    assert main(flags) == 0
    assert [not a.no_progress for a in seen] == [progress]
    warned = [w for w in recwarn if issubclass(w.category, UcprDeprecationWarning)]
    assert len(warned) == int(deprecated)
    if deprecated:
        assert "--progress is deprecated and does nothing" in str(warned[0].message)


def test_demo_bad_flag(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["-n", "0"])
    assert exc.value.code == 2
    assert "expected an integer > 0" in capsys.readouterr().err


@pytest.mark.skipif(shutil.which("make") is None, reason="needs make")
def test_make_demo_passes_the_budget(tmp_path):
    repo = Path(__file__).resolve().parents[2]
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

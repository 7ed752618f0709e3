"""Training's evaluation callback logs the task metrics to TensorBoard, and ``--save-freq``
(option or config key) sets the checkpoint interval, validated in one line."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from tests.cli_checks import TINY_PPO
from ucpr_gym.cli import main

TASK_KEYS = ("eval/rms_error_m", "eval/slack_events", "eval/tension_ripple_n_s")


def _train(tmp_path: Path, env: str = "UCPR-v0", extra=(), config=None) -> list[str]:
    cfg = tmp_path / "ppo.yaml"
    cfg.write_text(yaml.safe_dump({env: {**TINY_PPO, **(config or {})}}))
    argv = ["train", "--env", env, "--algo", "ppo", "--config", str(cfg), "-n", "256"]
    return [*argv, "-f", str(tmp_path / "runs"), "--no-progress", *extra]


def _scalars(run: Path) -> dict[str, list[float]]:
    (events,) = (run / "tb").rglob("events.out.tfevents.*")
    acc = EventAccumulator(str(events))
    acc.Reload()
    return {tag: [e.value for e in acc.Scalars(tag)] for tag in acc.Tags()["scalars"]}


def test_the_evaluation_logs_the_task_metrics_to_tensorboard(tmp_path):
    extra = ["--eval-freq", "128", "--eval-episodes", "1", "--env-kwargs", "speed=16"]
    assert main(_train(tmp_path, extra=extra)) == 0
    scalars = _scalars(tmp_path / "runs" / "ppo" / "UCPR-v0_1")
    for key in (*TASK_KEYS, "eval/success_rate", "eval/mean_reward"):
        assert len(scalars.get(key, [])) == 2, (key, sorted(scalars))  # at 128 and 256 steps
    assert all(0 < v < 0.05 for v in scalars["eval/rms_error_m"])  # metres
    assert all(v > 0 for v in scalars["eval/tension_ripple_n_s"])
    assert "eval/collisions" not in scalars  # no obstacles on UCPR-v0


def test_the_masts_evaluation_also_logs_collisions_and_clearance(tmp_path):
    extra = ["--eval-freq", "256", "--eval-episodes", "1", "--vec-env", "dummy"]
    assert main(_train(tmp_path, "UCPR-Masts-v1", extra=extra, config={"n_steps": 64})) == 0
    scalars = _scalars(tmp_path / "runs" / "ppo" / "UCPR-Masts-v1_1")
    for key in (*TASK_KEYS, "eval/collisions", "eval/min_clearance_m", "eval/slack_steps"):
        assert len(scalars.get(key, [])) == 1, (key, sorted(scalars))


def _checkpoints(tmp_path: Path) -> list[str]:
    folder = tmp_path / "runs" / "ppo" / "UCPR-v0_1" / "checkpoints"
    return sorted(p.name for p in folder.glob("model_*_steps.zip"))


def test_save_freq_sets_the_checkpoint_interval(tmp_path):
    extra = ["--eval-freq", "0", "--save-freq", "128", "--env-kwargs", "speed=16"]
    assert main(_train(tmp_path, extra=extra)) == 0
    assert _checkpoints(tmp_path) == ["model_128_steps.zip", "model_256_steps.zip"]
    cfg = yaml.safe_load((tmp_path / "runs/ppo/UCPR-v0_1/config.yml").read_text())
    assert cfg["save_freq"] == 128


def test_save_freq_from_the_config(tmp_path):
    extra = ["--eval-freq", "0", "--env-kwargs", "speed=16"]
    assert main(_train(tmp_path, extra=extra, config={"save_freq": 256})) == 0
    assert _checkpoints(tmp_path) == ["model_256_steps.zip"]


@pytest.mark.parametrize("value", ["0", "-5", "1.5", "many"])
def test_a_bad_save_freq_option_is_one_line(tmp_path, capsys, value):
    with pytest.raises(SystemExit) as usage:
        main(_train(tmp_path, extra=["--save-freq", value]))
    err = capsys.readouterr().err
    assert usage.value.code == 2 and f"--save-freq: expected an integer > 0, got '{value}'" in err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "runs").exists()


@pytest.mark.parametrize("value", [0, -5, 1.5, "many", True])
def test_a_bad_save_freq_in_the_config_is_one_line(tmp_path, capsys, value):
    assert main(_train(tmp_path, config={"save_freq": value})) == 2
    err = capsys.readouterr().err
    assert "save_freq must be an integer > 0" in err and repr(value) in err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "runs").exists()

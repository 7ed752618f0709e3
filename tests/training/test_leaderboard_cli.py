"""``ucpr evaluate --leaderboard`` end to end (five tiny training runs as one learned policy,
scripted rows, refusals before any work) and its progress bars (stderr only)."""

from __future__ import annotations

import csv
from dataclasses import replace
from pathlib import Path

import pytest
import yaml

from tests.cli_checks import TINY_PPO
from ucpr_gym.cli import main
from ucpr_gym.evaluation.leaderboard import PROTOCOLS, read_board


@pytest.fixture
def two_episode_protocol(monkeypatch):
    """UCPR-v0's protocol with 2 episodes (10000-10001), so that a test runs in seconds."""
    monkeypatch.setitem(PROTOCOLS, "UCPR-v0", replace(PROTOCOLS["UCPR-v0"], episodes=2))


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _evaluate(tmp_path: Path, *extra: str) -> list[str]:
    out = ["evaluate", "--env", "UCPR-v0", "--episodes", "2", "--out", str(tmp_path / "eval")]
    return [*out, *extra]


def test_five_training_seeds_make_one_learned_row(tmp_path, capsys, two_episode_protocol):
    config = tmp_path / "ppo.yaml"
    config.write_text(yaml.safe_dump({"UCPR-v0": TINY_PPO}))
    train = ["train", "--env", "UCPR-v0", "--algo", "ppo", "--config", str(config)]
    train += ["--seeds", "0-4", "-f", str(tmp_path / "runs"), "--eval-freq", "0"]
    assert main([*train, "--no-progress"]) == 0
    runs = [str(tmp_path / "runs" / "ppo" / f"UCPR-v0_{k}") for k in range(1, 6)]
    board = tmp_path / "leaderboard_UCPR-v0.csv"
    argv = _evaluate(tmp_path, "--model", *runs, "--baselines", "none", "--no-progress")
    assert main([*argv, "--leaderboard", str(board), "--policy-name", "tiny PPO"]) == 0
    (row,) = _rows(board)
    assert (row["policy"], row["kind"], row["algo"], row["seeds"], row["n_seeds"]) == (
        "tiny PPO",
        "learned",
        "ppo",
        "0-4",
        "5",
    )
    assert row["steps"] == "128" and row["statistic"] == "IQM across training seeds"
    assert float(row["wall_time_s_per_seed"]) > 0  # the runs recorded their wall time
    assert row["episodes"] == "2" and row["eval_seeds"] == "10000-10001"
    assert (
        row["command"].startswith("ucpr evaluate --env UCPR-v0")
        and "--leaderboard" in (row["command"])
    )
    lo, mid, hi = (float(row[f"rms_error_m{s}"]) for s in ("_lo", "", "_hi"))
    assert lo <= mid <= hi and mid > 0
    # four of them are refused, in one line, before any work: no --out folder
    capsys.readouterr()
    four = _evaluate(tmp_path / "x", "--model", *runs[:4], "--baselines", "none")
    assert main([*four, "--leaderboard", str(board)]) == 2
    err = capsys.readouterr().err
    assert "needs >= 5 training seeds" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists() and len(read_board(board, "UCPR-v0")) == 1


def test_scripted_rows_then_one_replaced(tmp_path, capsys, two_episode_protocol):
    board = tmp_path / "board.csv"
    argv = _evaluate(tmp_path, "--baselines", "zero,integral", "--no-progress")
    assert main([*argv, "--leaderboard", str(board)]) == 0
    first = board.read_text().splitlines(keepends=True)
    assert [r["policy"] for r in _rows(board)] == ["zero", "integral"]
    assert {r["statistic"] for r in _rows(board)} == {"mean over evaluation episodes"}
    again = _evaluate(tmp_path, "--baselines", "zero", "--no-progress")
    assert main([*again, "--leaderboard", str(board)]) == 0
    second = board.read_text().splitlines(keepends=True)
    assert second[2] == first[2] and second[0] == first[0]  # header and integral: same bytes
    assert "--baselines zero --no-progress" in second[1]


def test_off_protocol_and_policy_name_alone_are_refused(tmp_path, capsys):
    board = tmp_path / "board.csv"
    assert main([*_evaluate(tmp_path, "--baselines", "zero"), "--leaderboard", str(board)]) == 2
    err = capsys.readouterr().err
    assert "protocol is 100 episodes on seeds 10000-10099" in err and "\n" not in err.strip()
    assert not board.exists() and not (tmp_path / "eval").exists()
    with pytest.raises(SystemExit) as usage:  # a usage error, as argparse's own
        main([*_evaluate(tmp_path, "--baselines", "zero"), "--policy-name", "z"])
    assert usage.value.code == 2 and "give --leaderboard too" in capsys.readouterr().err


def test_evaluate_shows_a_progress_bar_per_policy_on_stderr_only(tmp_path, capsys):
    argv = _evaluate(tmp_path, "--baselines", "zero,integral")
    assert main(argv) == 0
    shown = capsys.readouterr()
    assert "zero: 100%" in shown.err and "integral: 100%" in shown.err
    assert "2/2" in shown.err and "episode" in shown.err
    assert main([*argv, "--no-progress"]) == 0
    quiet = capsys.readouterr()
    assert "100%" not in quiet.err and "episode/s" not in quiet.err
    assert quiet.out == shown.out  # stdout (the tables) is the same with or without the bars

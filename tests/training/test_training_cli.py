"""The training commands as the installed ``ucpr`` command runs them: ``ucpr train`` and
``ucpr evaluate`` with tiny budgets, the steps actually trained, the missing-extra message, the
``agents`` shims, the version banner and ``py.typed``."""

from __future__ import annotations

import csv
import re
import shlex
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest
import yaml

import ucpr_gym
from tests.cli_checks import TINY_PPO
from ucpr_gym.cli import main

REPO = Path(__file__).resolve().parents[2]
TINY = {
    "ppo": TINY_PPO,
    "sac": {
        "n_timesteps": 128,
        "n_envs": 2,
        "learning_starts": 32,
        "batch_size": 16,
        "buffer_size": 500,
        "policy_kwargs": {"net_arch": [8]},
    },
}


def _config(tmp_path: Path, algo: str) -> Path:
    path = tmp_path / f"{algo}.yaml"
    path.write_text(yaml.safe_dump({"UCPR-v0": TINY[algo]}))
    return path


def _train_argv(tmp_path: Path, algo: str, n: int) -> list[str]:
    return [
        "train",
        "--env",
        "UCPR-v0",
        "--algo",
        algo,
        "--config",
        str(_config(tmp_path, algo)),
        "-n",
        str(n),
        "-f",
        str(tmp_path / "runs"),
        "--eval-freq",
        "0",
        "--no-progress",
        "--env-kwargs",
        "speed=16",
    ]


# PPO: whole rollouts of n_steps x n_envs = 128; SAC: steps of n_envs = 2
@pytest.mark.parametrize(("algo", "asked", "taken"), [("ppo", 100, 128), ("sac", 101, 102)])
def test_ucpr_train_records_the_steps_it_took(tmp_path, capsys, algo, asked, taken):
    argv = _train_argv(tmp_path, algo, asked)
    assert main(argv) == 0
    run = tmp_path / "runs" / algo / "UCPR-v0_1"
    cfg = yaml.safe_load((run / "config.yml").read_text())
    assert (cfg["n_timesteps"], cfg["n_timesteps_trained"]) == (asked, taken)
    out = capsys.readouterr().out
    assert f"trained {taken} steps (asked for {asked}" in out and str(run) in out
    assert (run / "command.txt").read_text() == shlex.join(["ucpr", *argv]) + "\n"


def test_exact_budget_prints_no_note(tmp_path, capsys):
    assert main(_train_argv(tmp_path, "ppo", 256)) == 0
    assert "trained 256 steps; run saved to" in capsys.readouterr().out


def test_ucpr_evaluate_a_trained_run(tmp_path, capsys):
    assert main(_train_argv(tmp_path, "ppo", 128)) == 0
    run = tmp_path / "runs" / "ppo" / "UCPR-v0_1"
    out = tmp_path / "eval"
    argv = ["evaluate", "--env", "UCPR-v0", "--model", str(run), "--baselines", "zero"]
    assert main([*argv, "--episodes", "1", "--out", str(out)]) == 0
    table = (out / "results.md").read_text()
    assert "| zero | 1 |" in table and "ppo:UCPR-v0_1" in table
    # evaluated on the model's env_kwargs from config.yml: 250-step episodes at speed 16
    with open(out / "episodes.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 and all(float(r["steps"]) <= 250 for r in rows)
    assert any(float(r["steps"]) == 250 for r in rows)


def test_bare_env_kwargs_puts_models_of_other_kwargs_on_the_default_env(tmp_path, capsys):
    for extra in ([], ["reward_weights={tension_smoothness: 1.0}"]):
        assert main([*_train_argv(tmp_path, "ppo", 128), *extra]) == 0
    runs = [str(tmp_path / "runs" / "ppo" / f"UCPR-v0_{k}") for k in (1, 2)]
    argv = ["evaluate", "--env", "UCPR-v0", "--model", runs[0], "--model", runs[1]]
    argv += ["--baselines", "none", "--episodes", "1", "--out", str(tmp_path / "eval")]
    assert main(argv) == 2
    assert "different env_kwargs" in capsys.readouterr().err
    assert main([*argv, "--env-kwargs"]) == 0
    with open(tmp_path / "eval" / "episodes.csv", newline="") as fh:
        steps = [float(r["steps"]) for r in csv.DictReader(fh)]
    assert steps == [500.0, 500.0]  # the default speed 8, not the speed 16 of training


@pytest.mark.parametrize("command", ["train", "imitate", "demo"])
def test_without_the_train_extra_one_line_and_exit_2(tmp_path, capsys, monkeypatch, command):
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)  # import fails
    argv = {
        "train": _train_argv(tmp_path, "ppo", 128),
        "imitate": ["imitate", "--env", "UCPR-v0", "-f", str(tmp_path / "runs")],
        "demo": ["demo", "--out", str(tmp_path / "demo")],
    }[command]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith(f"ucpr {command}: error:")
    assert "stable_baselines3" in err and "ucpr_gym[train]" in err and "cpu" in err
    assert not (tmp_path / "runs").exists() and not (tmp_path / "demo").exists()


def test_evaluate_baselines_need_no_train_extra(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)
    out = tmp_path / "eval"
    argv = ["evaluate", "--env", "UCPR-v0", "--baselines", "zero", "--episodes", "1"]
    assert main([*argv, "--out", str(out), "--env-kwargs", "speed=16"]) == 0
    assert "| zero | 1 |" in (out / "results.md").read_text()
    assert main([*argv, "--out", str(out), "--model", str(tmp_path)]) == 2
    assert "ucpr_gym[train]" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["train", "evaluate", "imitate", "demo"])
def test_agents_shims_are_the_package_commands(name):
    import importlib

    shim = importlib.import_module(f"agents.{name}")
    from ucpr_gym.cli import TRAINING_COMMANDS

    real = importlib.import_module(TRAINING_COMMANDS[name])
    assert shim.main is real.main and set(shim.__all__) == set(real.__all__)
    assert all(getattr(shim, n) is getattr(real, n) for n in real.__all__)


def test_python_m_agents_still_works_in_the_repository():
    res = subprocess.run(
        [sys.executable, "-m", "agents.train", "--help"],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=False,
    )
    assert res.returncode == 0 and res.stdout.startswith("usage: python -m agents.train")
    res = subprocess.run(
        [sys.executable, "-m", "agents.train", "--env", "UCPR-v1", "--algo", "ppo"],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=False,
    )
    assert res.returncode == 2
    assert res.stderr.startswith("python -m agents.train: error: unknown --env 'UCPR-v1'")


def test_version_banner(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    line = capsys.readouterr().out.strip()
    assert re.fullmatch(r"ucpr_gym \S+ \(python 3\.\d+\.\d+, gymnasium \S+, pybullet \S+\)", line)
    assert line.startswith(f"ucpr_gym {ucpr_gym.__version__} ")
    assert f"gymnasium {metadata.version('gymnasium')}," in line
    assert f"pybullet {metadata.version('pybullet')})" in line


def test_package_is_typed_and_ships_the_marker():
    assert (Path(ucpr_gym.__file__).parent / "py.typed").is_file()
    pyproject = (REPO / "pyproject.toml").read_text()
    assert '"ucpr_gym" = ["py.typed"' in pyproject and '"ucpr_gym.training"' in pyproject

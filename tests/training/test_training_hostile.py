"""Failed starts of the training commands: one stderr line, exit 2, no run folder left and no
run number burnt; a crafted vecnormalize.pkl in a run folder runs nothing."""

from __future__ import annotations

import os
import pickle
from pathlib import Path

import gymnasium as gym
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from agents import evaluate as ev  # noqa: E402
from agents import train as tr  # noqa: E402
from tests.cli_checks import exit2 as _exit2

TINY = {
    "n_timesteps": 64,
    "n_envs": 1,
    "normalize": True,
    "n_steps": 32,
    "batch_size": 32,
    "n_epochs": 1,
    "policy_kwargs": {"net_arch": [8]},
}
TINY_SAC = {
    "n_timesteps": 64,
    "normalize": True,
    "learning_starts": 8,
    "batch_size": 8,
    "buffer_size": 100,
    "policy_kwargs": {"net_arch": [8]},
}
FAST = ["--env-kwargs", "speed=16"]


def _config(tmp_path: Path, base: dict | None = None, **extra) -> Path:
    path = tmp_path / f"cfg_{len(list(tmp_path.glob('cfg_*')))}.yaml"
    path.write_text(yaml.safe_dump({"UCPR-v0": {**(base or TINY), **extra}}))
    return path


def _argv(tmp_path: Path, *extra: str, algo: str = "ppo", config: Path | None = None):
    config = _config(tmp_path) if config is None else config
    return [
        "--env",
        "UCPR-v0",
        "--algo",
        algo,
        "--config",
        str(config),
        "-f",
        str(tmp_path / "runs"),
        "--eval-freq",
        "0",
        "--no-progress",
        *FAST,
        *extra,
    ]


def _saved_model(tmp_path: Path, env: gym.Env, name: str, algo: str = "PPO") -> Path:
    """A model.zip of ``algo`` for ``env``'s spaces in folder ``name`` (untrained)."""
    import stable_baselines3 as sb3

    folder = tmp_path / name
    folder.mkdir()
    kwargs = {"n_steps": 32, "batch_size": 32} if algo == "PPO" else {"buffer_size": 100}
    getattr(sb3, algo)("MlpPolicy", env, **kwargs).save(str(folder / "model.zip"))
    env.close()
    return folder


class _Shell:
    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def test_bad_starts_leave_no_folder_and_burn_no_run_number(tmp_path, capsys):
    empty = tmp_path / "empty_run"
    empty.mkdir()
    (empty / "model.zip").write_bytes(b"")
    corrupt = tmp_path / "corrupt_run"
    corrupt.mkdir()
    (corrupt / "model.zip").write_bytes(b"PK\x03\x04 not a zip")
    bad_starts = [
        _argv(tmp_path, "--resume", str(empty)),
        _argv(tmp_path, "--resume", str(corrupt)),
        _argv(tmp_path, config=_config(tmp_path, policy="NoSuchPolicy")),
        _argv(tmp_path, "--env-kwargs", "path=random", "speed=1000"),  # fails at reset
        _argv(tmp_path, config=_config(tmp_path, learning_rate="fast")),
    ]
    for argv in bad_starts:
        _exit2(tr.main, argv, capsys)
        assert not (tmp_path / "runs").exists(), argv
    assert tr.main(_argv(tmp_path)) == 0
    assert sorted(p.name for p in (tmp_path / "runs" / "ppo").iterdir()) == ["UCPR-v0_1"]
    assert (tmp_path / "runs" / "ppo" / "UCPR-v0_1" / "vecnormalize.npz").is_file()


@pytest.mark.parametrize(
    ("case", "match"),
    [
        ("other_env", "other"),
        ("sac_resumes_ppo", "sac"),
        ("truncated_vecnormalize", "not VecNormalize statistics"),
        ("learning_rate", "learning_rate"),
        ("n_envs", "n_envs"),
        ("seed", "--seed"),
        ("env_kwarg", "notakwarg"),
        ("log_folder_file", "not a directory"),
    ],
)
def test_failed_starts_are_one_line(tmp_path, capsys, case, match):
    if case == "other_env":
        run = _saved_model(tmp_path, gym.make("UCPR-Masts-v0"), "masts_run")
        argv = _argv(tmp_path, "--resume", str(run))
    elif case == "sac_resumes_ppo":
        run = _saved_model(tmp_path, gym.make("UCPR-v0"), "ppo_run")
        argv = _argv(tmp_path, "--resume", str(run), algo="sac", config=_config(tmp_path, TINY_SAC))
    elif case == "truncated_vecnormalize":
        run = _saved_model(tmp_path, gym.make("UCPR-v0"), "ppo_run")
        (run / "vecnormalize.pkl").write_bytes(b"\x80\x04\x95\x10\x00")
        argv = _argv(tmp_path, "--resume", str(run))
    elif case == "learning_rate":
        argv = _argv(tmp_path, config=_config(tmp_path, learning_rate="fast"))
    elif case == "n_envs":
        argv = _argv(tmp_path, config=_config(tmp_path, n_envs=0))
    elif case == "seed":
        argv = _argv(tmp_path, "--seed", "-1")
    elif case == "env_kwarg":
        argv = _argv(tmp_path, "--env-kwargs", "notakwarg=1")
    else:
        (tmp_path / "afile").write_text("keep")
        argv = [*_argv(tmp_path), "-f", str(tmp_path / "afile")]
    err = _exit2(tr.main, argv, capsys)
    assert match in err
    assert not (tmp_path / "runs").exists()
    if case == "log_folder_file":
        assert (tmp_path / "afile").read_text() == "keep"


def test_evaluate_out_to_a_file_is_one_line(tmp_path, capsys):
    (tmp_path / "afile").write_text("keep")
    argv = ["--env", "UCPR-v0", "--baselines", "zero", "--episodes", "1", *FAST]
    assert "not a directory" in _exit2(ev.main, [*argv, "--out", str(tmp_path / "afile")], capsys)
    assert (tmp_path / "afile").read_text() == "keep"


@pytest.mark.parametrize("command", ["evaluate", "resume"])
def test_crafted_vecnormalize_pickle_runs_nothing(tmp_path, capsys, command):
    run = _saved_model(tmp_path, gym.make("UCPR-v0", speed=16.0), "run")
    marker = tmp_path / "pwned"
    (run / "vecnormalize.pkl").write_bytes(pickle.dumps(_Shell(marker)))
    if command == "evaluate":
        argv = ["--env", "UCPR-v0", "--model", str(run), "--baselines", "none", *FAST]
        err = _exit2(ev.main, [*argv, "--episodes", "1", "--out", str(tmp_path / "o")], capsys)
    else:
        err = _exit2(tr.main, _argv(tmp_path, "--resume", str(run)), capsys)
    assert "not allowed" in err and not marker.exists()

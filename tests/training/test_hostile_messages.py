"""The one-line errors of the training commands name the file they are about and say what is
wrong with it: a write cut by a file-size limit (as on a full disk), a study journal that is
not one, an expert-data file that is no ``.npz``, an ``--out`` behind a symlink loop; and they
never show a database password."""

from __future__ import annotations

import os
import re
import resource
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

from tests.cli_checks import TINY_PPO, exec_after_fork, exit2  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
FAST = ["--env-kwargs", "speed=16"]


def _limited(limit_bytes: int, *argv: str) -> str:
    """``ucpr *argv`` in a subprocess whose files may not grow past ``limit_bytes``; returns
    its one stderr line (checked: exit 2, no traceback)."""

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))

    with exec_after_fork():
        res = subprocess.run(
            [sys.executable, "-m", "ucpr_gym.cli", *argv],
            capture_output=True,
            text=True,
            preexec_fn=limit,
            env={**os.environ, "PYTHONPATH": str(REPO), "PYTHONWARNINGS": "ignore"},
            check=False,
            timeout=600,
        )
    err = res.stderr.strip()
    assert res.returncode == 2, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


def _tiny_config(tmp_path: Path) -> Path:
    import yaml

    path = tmp_path / "ppo.yaml"
    path.write_text(yaml.safe_dump({"UCPR-v0": {**TINY_PPO, "n_envs": 1, "n_timesteps": 64}}))
    return path


def test_train_under_a_file_size_limit_names_the_file(tmp_path):
    runs = tmp_path / "runs"
    err = _limited(20_000, "train", "--env", "UCPR-v0", "--algo", "ppo", "--config",
                   str(_tiny_config(tmp_path)), "-f", str(runs), "--eval-freq", "0",
                   "--no-progress", *FAST)  # fmt: skip
    # the file of the run folder it was written for, not of the hidden staging folder
    assert f"{runs}/ppo/UCPR-v0_1/model.zip: File too large (the run was not saved)" in err, err
    assert not runs.exists()  # no half-made run folder, no staging folder, no empty parents


def test_imitate_under_a_file_size_limit_names_the_file(tmp_path):
    runs = tmp_path / "runs"
    err = _limited(30_000, "imitate", "--env", "UCPR-v0", "--episodes", "1", "--dagger", "0",
                   "--epochs", "1", "-f", str(runs), "--no-progress", *FAST)  # fmt: skip
    assert ".partial" not in err, err
    named = re.escape(f"{runs}/bc/UCPR-v0_1/")
    pattern = (
        named + r"(model\.zip|expert_rollouts\.npz): File too large \(the run was not saved\)$"
    )
    assert re.search(pattern, err), err
    assert not runs.exists()


def test_train_interrupted_during_learning_leaves_no_run_folder(tmp_path):
    """The run folder appears only complete: an interrupt inside ``learn`` (after checkpoints
    and Monitor files exist in the hidden folder) removes everything it made."""
    from stable_baselines3.common.callbacks import BaseCallback

    from ucpr_gym.training.sb3.train import train

    class Interrupt(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps >= 32:
                raise KeyboardInterrupt
            return True

    runs = tmp_path / "runs"
    with pytest.raises(KeyboardInterrupt):
        train("UCPR-v0", "ppo", _tiny_config(tmp_path), log_folder=runs, eval_freq=0,
              save_freq=16, progress_bar=False, env_kwargs={"speed": 16},
              callbacks=[Interrupt()])  # fmt: skip
    assert not runs.exists()
    run = train("UCPR-v0", "ppo", _tiny_config(tmp_path), log_folder=runs, eval_freq=0,
                progress_bar=False, env_kwargs={"speed": 16})  # fmt: skip
    assert run == runs / "ppo" / "UCPR-v0_1" and (run / "model.zip").is_file()  # no number burnt
    assert sorted(p.name for p in (runs / "ppo").iterdir()) == ["UCPR-v0_1"]


def test_tune_under_a_file_size_limit_names_the_journal(tmp_path):
    err = _limited(2_000, "tune", "--env", "UCPR-v0", "--algo", "ppo", "-n", "64",
                   "--n-trials", "1", "-f", str(tmp_path / "runs"), "--no-progress")  # fmt: skip
    assert "study.journal: File too large" in err, err


@pytest.mark.parametrize(
    "content", [b"\xff\xfe garbage\n", b'[1, 2]\n{"a": 1}\n', b"not json\n{}\n"]
)
def test_a_journal_that_is_not_one_is_named(tmp_path, capsys, content):
    from ucpr_gym.cli.tune import main

    journal = tmp_path / "runs" / "tune" / "s" / "study.journal"
    journal.parent.mkdir(parents=True)
    journal.write_bytes(content)
    for more in (["--n-trials", "1"], ["--report"]):
        argv = ["--env", "UCPR-v0", "--algo", "ppo", "-n", "64", "-f", str(tmp_path / "runs"),
                "--study-name", "s", *more]  # fmt: skip
        err = exit2(main, argv, capsys)
        assert f"{journal}: not an Optuna study journal" in err, err
    assert journal.read_bytes() == content


@pytest.mark.parametrize(
    "url",
    [
        "postgresql://bob:s3cret-pw@[::1/db",
        "postgresql://bob:s3cret-pw@host:abc/db",
        "mysql://bob:s3cret-pw@host/db",
        "postgresql://bob:s3cret-pw@host:1/",
    ],
)
def test_a_malformed_storage_url_never_shows_its_password(tmp_path, capsys, url):
    from ucpr_gym.cli.tune import main

    argv = ["--env", "UCPR-v0", "--algo", "ppo", "--n-trials", "1", "--storage", url,
            "-f", str(tmp_path / "runs")]  # fmt: skip
    err = exit2(main, argv, capsys)
    assert "s3cret" not in err and "bob:***@" in err, err


@pytest.mark.parametrize("kind", ["csv", "npy"])
def test_expert_data_that_is_no_npz_says_so(tmp_path, capsys, kind):
    import numpy as np

    from agents import imitate as im

    path = tmp_path / f"data.{kind}"
    if kind == "csv":
        path.write_text("a,b\n1,2\n")
    else:
        np.save(path, np.zeros(3))
    argv = ["--env", "UCPR-v0", "--episodes", "1", "--expert-data", str(path), "-f",
            str(tmp_path / "runs")]  # fmt: skip
    err = exit2(im.main, argv, capsys)
    assert f"{path} is not an expert-rollouts file (not an .npz archive)" in err, err
    assert "pickled" not in err


@pytest.mark.parametrize("below", ["", "sub", "a/b"])
def test_evaluate_out_behind_a_symlink_loop_says_so(tmp_path, capsys, below):
    from agents import evaluate as ev

    (tmp_path / "loop1").symlink_to(tmp_path / "loop2")
    (tmp_path / "loop2").symlink_to(tmp_path / "loop1")
    out = tmp_path / "loop1" / below if below else tmp_path / "loop1"
    argv = ["--env", "UCPR-v0", "--baselines", "zero", "--episodes", "1", "--out", str(out)]
    err = exit2(ev.main, argv, capsys)
    assert f"{tmp_path / 'loop1'} is a symlink loop" in err, err
    assert sorted(os.listdir(tmp_path)) == ["loop1", "loop2"]

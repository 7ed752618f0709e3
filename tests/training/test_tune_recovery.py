"""``ucpr tune`` after a crash: a journal whose last line was torn mid-write is repaired (a copy
kept), and the trial of a killed worker (a real SIGKILL, on a real PostgreSQL cluster and in the
journal under PID reuse) is failed after the grace period and its parameters retried, so that
the study still ends with exactly ``--n-trials`` finished trials and none RUNNING."""

from __future__ import annotations

import os
import signal
import socket
import time

import pytest

pytest.importorskip("optuna")
pytest.importorskip("stable_baselines3")

import optuna  # noqa: E402
import sqlalchemy  # noqa: E402
from optuna.trial import TrialState  # noqa: E402

from tests.training.test_tune import (  # noqa: E402
    _args,
    _check_attrs,
    _space,
    _tune,
    _worker,
    pg_url,  # noqa: F401 (the fixture)
)
from ucpr_gym.config_io import load_yaml  # noqa: E402
from ucpr_gym.training.tune.heartbeat import budget_used  # noqa: E402
from ucpr_gym.training.tune.storage import JOURNAL_NAME, driver_url  # noqa: E402

FAST_BEAT = ("--heartbeat-interval", "1")  # grace 3 s


def _journal_study(journal, name: str = "ppo-UCPR-v0"):
    storage = optuna.storages.journal.JournalStorage(
        optuna.storages.journal.JournalFileBackend(str(journal))
    )
    return optuna.load_study(study_name=name, storage=storage)


def _ends_with_exactly(trials, n_trials: int) -> None:
    assert not [t.number for t in trials if not t.state.is_finished()], trials
    assert budget_used(trials) == n_trials
    counted = [t for t in trials if t.state in (TrialState.COMPLETE, TrialState.PRUNED)]
    assert len(counted) == n_trials, [t.state for t in trials]


def test_a_torn_last_journal_line_is_dropped_with_a_copy_kept(tmp_path, capsys):
    space = _space(tmp_path / "space")
    runs = tmp_path / "runs"
    args = _args(space, runs, "--pruner", "none")
    assert _tune([*args, "--n-trials", "1"]) == 0, capsys.readouterr().err
    journal = runs / "tune" / "ppo-UCPR-v0" / JOURNAL_NAME
    whole = journal.read_bytes()
    last = whole.rstrip(b"\n").rsplit(b"\n", 1)[-1]
    torn = whole + last[: len(last) // 2]  # a record cut off mid-write
    journal.write_bytes(torn)
    capsys.readouterr()
    assert _tune([*args, "--n-trials", "2"]) == 0, capsys.readouterr().err
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if "torn" in line]
    assert len(lines) == 1 and lines[0].startswith(f"{journal}: dropped its torn last record")
    copies = list(journal.parent.glob(f"{JOURNAL_NAME}.torn-*"))
    assert len(copies) == 1 and copies[0].read_bytes() == torn and str(copies[0]) in lines[0]
    assert journal.read_bytes().startswith(whole) and journal.read_bytes().endswith(b"\n")
    trials = _journal_study(journal).get_trials()
    assert [t.state for t in trials] == [TrialState.COMPLETE] * 2
    assert _tune([*args, "--report"]) == 0, capsys.readouterr().err  # and it reads back
    assert "2 trials (complete 2)" in capsys.readouterr().out
    assert _tune([*args, "--n-trials", "2"]) == 0  # a whole journal is left as it is
    assert "torn" not in capsys.readouterr().err
    assert len(list(journal.parent.glob(f"{JOURNAL_NAME}.torn-*"))) == 1


def test_a_journal_trial_whose_heartbeat_stopped_is_retried_despite_pid_reuse(tmp_path, capsys):
    space = _space(tmp_path / "space")
    runs = tmp_path / "runs"
    args = _args(space, runs, "--pruner", "none", *FAST_BEAT)
    assert _tune([*args, "--n-trials", "1"]) == 0, capsys.readouterr().err
    journal = runs / "tune" / "ppo-UCPR-v0" / JOURNAL_NAME
    study = _journal_study(journal)
    dead = study.ask(fixed_distributions=study.trials[0].distributions)
    # its worker "lives" (PID 1 always does) but has not beaten for 100 s
    dead.set_user_attr("worker", f"{socket.gethostname()}:1")
    dead.set_user_attr("heartbeat", time.time() - 100.0)
    capsys.readouterr()
    assert _tune([*args, "--n-trials", "2"]) == 0, capsys.readouterr().err
    out = capsys.readouterr().out
    assert "trial 1 fail: its worker stopped beating; retried as trial 2" in out, out
    trials = _journal_study(journal).get_trials()
    assert [t.state for t in trials] == [TrialState.COMPLETE, TrialState.FAIL, TrialState.COMPLETE]
    assert "stopped beating" in trials[1].user_attrs["error"]
    assert trials[2].params == dead.params and trials[2].system_attrs["failed_trial"] == 1
    assert "error" not in trials[2].user_attrs
    _ends_with_exactly(trials, 2)
    _check_attrs(trials)


def _training(url: str, n_params: int) -> bool:
    """Whether a trial has sampled all its ``n_params`` parameters (it trains) and has beaten
    once. (Killed while it samples, its retry keeps the ones drawn and samples the rest.)"""
    engine = sqlalchemy.create_engine(driver_url(url))
    query = (
        "SELECT count(*) FROM trial_heartbeats JOIN trial_params USING (trial_id) "
        f"GROUP BY trial_id HAVING count(*) >= {int(n_params)}"
    )
    try:
        with engine.connect() as conn:
            return conn.execute(sqlalchemy.text(query)).first() is not None
    except sqlalchemy.exc.ProgrammingError:  # the worker has not created Optuna's tables yet
        return False
    finally:
        engine.dispose()


def test_a_sigkilled_postgres_worker_s_trial_is_failed_and_retried(pg_url, tmp_path, capsys):  # noqa: F811
    space = _space(tmp_path / "space")
    args = ["--storage", pg_url, "--study-name", "killed", "--n-trials", "2", "--pruner", "none"]
    args = _args(space, tmp_path / "w0", *args, *FAST_BEAT)
    victim = _worker(args)
    deadline = time.monotonic() + 120
    n_params = len(load_yaml(space)["params"])
    while not _training(pg_url, n_params):
        assert victim.poll() is None and time.monotonic() < deadline, victim.communicate()
        time.sleep(0.05)
    os.kill(victim.pid, signal.SIGKILL)
    victim.communicate(timeout=30)
    study = optuna.load_study(study_name="killed", storage=driver_url(pg_url))
    assert [t.state for t in study.get_trials()] == [TrialState.RUNNING]  # killed mid-trial
    killed = study.trials[0]
    assert _tune(_args(space, tmp_path / "w1", *args[args.index("--storage") :])) == 0
    out = capsys.readouterr().out
    trials = study.get_trials()
    assert trials[0].state == TrialState.FAIL
    retry = [t for t in trials if t.system_attrs.get("failed_trial") == 0]
    assert len(retry) == 1 and retry[0].params == killed.params and killed.params, trials
    assert f"trial 0 fail: its worker stopped beating; retried as trial {retry[0].number}" in out
    assert f"{len(trials)} trials (complete 2, fail 1)" in out, out
    _ends_with_exactly(trials, 2)

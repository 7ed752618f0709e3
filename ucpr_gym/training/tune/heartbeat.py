"""Trials of killed workers: every running trial beats, and a trial that stops beating is failed
and its parameters retried, so that a study still ends with exactly ``--n-trials`` finished
trials and none RUNNING.

- PostgreSQL: Optuna's RDB heartbeat (``RDBStorage(heartbeat_interval=…, grace_period=…,
  heartbeat_stale_trial_callback=…)``); Optuna's own thread beats while a trial runs.
- Journal file: Optuna 5's ``JournalStorage`` has no heartbeat, so a trial carries the user
  attribute ``heartbeat`` (Unix time, s), which :func:`journal_heartbeat` refreshes every
  interval; before it first beats, its start time stands for it. A trial of a dead process of
  this host (its ``worker`` attribute ``host:pid``) is stale at once, one whose heartbeat is
  older than the grace period is stale whatever its PID says (PIDs are reused).

A stale trial becomes FAIL and :data:`RETRY` queues a WAITING copy of its parameters (its
``system_attrs`` name the failed trial, ``retry_history``), which the next ``ask`` runs; a
failed trial so replaced does not count toward ``--n-trials`` (:func:`budget_used`). After
:data:`MAX_RETRY` retries of the same parameters the last failure counts as a failed trial.
"""

from __future__ import annotations

import contextlib
import copy
import os
import socket
import threading
import time
import warnings
from collections.abc import Iterator
from typing import Any

import optuna
from optuna.trial import TrialState

__all__ = [
    "GRACE_FACTOR",
    "HEARTBEAT_ATTR",
    "MAX_RETRY",
    "budget_used",
    "fail_stale_trials",
    "grace_period_s",
    "journal_heartbeat",
    "retried_as",
    "retry_callback",
]

HEARTBEAT_ATTR = "heartbeat"
#: A trial is stale when it has not beaten for GRACE_FACTOR heartbeat intervals.
GRACE_FACTOR = 3
#: Times the parameters of a stale trial are retried before its failure counts.
MAX_RETRY = 3
_WORKER_ATTRS = ("worker", "error", HEARTBEAT_ATTR)


def grace_period_s(heartbeat_interval_s: float) -> float:
    """Seconds without a heartbeat after which a running trial is stale."""
    return GRACE_FACTOR * heartbeat_interval_s


def retry_callback() -> Any:
    """The callback that queues a stale trial's parameters again (Optuna's
    ``RetryHeartbeatStaleTrialCallback``, up to MAX_RETRY times), without the dead worker's
    ``worker``, ``error`` and ``heartbeat`` attributes (the retry's own would replace them only
    once it runs: until then another worker would take it for stale)."""
    with warnings.catch_warnings():  # experimental in Optuna 5: a warning on every use
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        retry = optuna.storages.RetryHeartbeatStaleTrialCallback(max_retry=MAX_RETRY)

    def callback(study: Any, trial: Any) -> None:
        trial = copy.deepcopy(trial)
        trial.user_attrs = {k: v for k, v in trial.user_attrs.items() if k not in _WORKER_ATTRS}
        retry(study, trial)

    return callback


def retried_as(trials: list[Any]) -> dict[int, int]:
    """``{failed trial number: number of the trial that retries it}``."""
    return {
        t.system_attrs["retry_history"][-1]: t.number
        for t in trials
        if t.system_attrs.get("retry_history")
    }


def budget_used(trials: list[Any]) -> int:
    """Trials that count toward ``--n-trials``: all but those a retry replaced."""
    return len(trials) - len(retried_as(trials))


def fail_stale_trials(study: Any, storage: Any, heartbeat_interval_s: float) -> list[int]:
    """Fail the study's stale RUNNING trials and queue their retries; returns their numbers.

    Call it under the ask lock (:func:`~ucpr_gym.training.tune.storage.ask_lock`), so that one
    worker only fails and retries each stale trial."""
    if getattr(storage, "engine", None) is not None:  # RDBStorage: Optuna's own heartbeat
        before = {t.number for t in study.get_trials(deepcopy=False, states=(TrialState.FAIL,))}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            optuna.storages.fail_stale_trials(study)
        after = study.get_trials(deepcopy=False, states=(TrialState.FAIL,))
        return sorted(t.number for t in after if t.number not in before)
    grace_s, now, host = grace_period_s(heartbeat_interval_s), time.time(), socket.gethostname()
    failed = []
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        who, _, pid = str(t.user_attrs.get("worker", "")).rpartition(":")
        if who == host and pid.isdigit() and not _alive(int(pid)):
            why = f"worker {who}:{pid} died"
        else:
            beat = t.user_attrs.get(HEARTBEAT_ATTR)
            if not isinstance(beat, (int, float)):
                start = t.datetime_start
                beat = start.timestamp() if start is not None else now
            if now - beat <= grace_s:
                continue
            why = f"worker {who or '?'}:{pid or '?'} stopped beating {now - beat:.0f} s ago"
        try:
            storage.set_trial_user_attr(t._trial_id, "error", why)
            storage.set_trial_state_values(t._trial_id, TrialState.FAIL)
        except optuna.exceptions.UpdateFinishedTrialError:
            continue  # it finished after all
        retry_callback()(study, storage.get_trial(t._trial_id))
        failed.append(t.number)
    return failed


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@contextlib.contextmanager
def journal_heartbeat(storage: Any, trial: Any, heartbeat_interval_s: float) -> Iterator[None]:
    """While the block runs, refresh ``trial``'s heartbeat attribute every interval (journal
    storage only; an RDBStorage beats by itself, and this does nothing there)."""
    if getattr(storage, "engine", None) is not None:
        yield
        return
    stop = threading.Event()

    def beat() -> None:
        while not stop.wait(heartbeat_interval_s):
            try:
                storage.set_trial_user_attr(trial._trial_id, HEARTBEAT_ATTR, time.time())
            except Exception:  # failed as stale by another worker, or the storage is gone
                return

    storage.set_trial_user_attr(trial._trial_id, HEARTBEAT_ATTR, time.time())
    thread = threading.Thread(target=beat, name="ucpr-tune-heartbeat", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()

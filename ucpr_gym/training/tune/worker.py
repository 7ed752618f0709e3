"""The loop of one ``ucpr tune`` worker: fail stale trials, count the study's trials and ask for
a new one under one lock (so the study ends with exactly ``--n-trials``), run it while it beats
(:mod:`~ucpr_gym.training.tune.heartbeat`), record how it ended."""

from __future__ import annotations

import contextlib
import math
import time
from pathlib import Path
from typing import Any

import optuna
from optuna.trial import TrialState

from ucpr_gym.training.sb3.factory import error_reason
from ucpr_gym.training.tune import trial as tune_trial
from ucpr_gym.training.tune.heartbeat import (
    MAX_RETRY,
    budget_used,
    fail_stale_trials,
    journal_heartbeat,
    retried_as,
)
from ucpr_gym.training.tune.storage import ask_lock

__all__ = ["run_worker", "sampler_pruner"]


def sampler_pruner(
    sampler_name: str, pruner_name: str, n_startup_trials: int, seeds: list[int] | None
) -> tuple[Any, Any]:
    """The Optuna sampler (GridSampler over ``seeds`` when given) and pruner."""
    if seeds is not None:
        sampler: Any = optuna.samplers.GridSampler({"seed": seeds})
    elif sampler_name == "random":
        sampler = optuna.samplers.RandomSampler()
    else:
        sampler = optuna.samplers.TPESampler(n_startup_trials=n_startup_trials)
    if pruner_name == "median":
        pruner: Any = optuna.pruners.MedianPruner(n_startup_trials=n_startup_trials)
    elif pruner_name == "halving":
        pruner = optuna.pruners.SuccessiveHalvingPruner()
    else:
        pruner = optuna.pruners.NopPruner()
    return sampler, pruner


def run_worker(
    study: Any,
    storage: Any,
    space: Any,
    n_timesteps: int,
    seeds: list[int] | None,
    n_trials: int,
    run_dir: Path,
    timeout_s: float | None,
    heartbeat_interval_s: float,
    progress: bool = False,
) -> None:
    """Run trials until the study has ``n_trials`` finished ones and none running (every
    worker counts and asks under one lock) or, with ``timeout_s``, until that many seconds have
    passed (no new trial then). A running trial beats every ``heartbeat_interval_s``.

    Each pass first fails the trials of killed workers (no heartbeat for the grace period) and
    queues their parameters again; a queued retry runs before any new trial. When the budget is
    used but trials of other workers still run, the worker waits for them (polling every
    heartbeat interval), so that it fails and retries a stale one.

    A trial that raises is FAIL with its error as the ``error`` attribute and the loop goes on;
    an interrupt (Ctrl-C, SIGTERM) fails the running trial (``error: interrupted``) and stops.
    """
    start = time.monotonic()
    current: dict[str, Any] = {}
    waiting_said = False
    while timeout_s is None or time.monotonic() - start < timeout_s:
        gate = contextlib.ExitStack()
        gate.enter_context(ask_lock(storage, study.study_name, run_dir))
        try:
            stale = fail_stale_trials(study, storage, heartbeat_interval_s)
            trials = study.get_trials(deepcopy=False)
            _print_stale(stale, trials)
            if budget_used(trials) >= n_trials and all(
                t.state != TrialState.WAITING for t in trials
            ):
                running = sum(t.state == TrialState.RUNNING for t in trials)
                if not running:
                    return
                gate.close()
                if not waiting_said:
                    print(f"waiting for {running} running trial(s) of other workers", flush=True)
                    waiting_said = True
                left = math.inf if timeout_s is None else timeout_s - (time.monotonic() - start)
                time.sleep(max(0.0, min(heartbeat_interval_s, left)))
                continue

            def objective(trial: Any, gate: contextlib.ExitStack = gate) -> float:
                trial.set_user_attr("worker", tune_trial.worker_id())
                gate.close()  # the trial exists and names its worker: other workers may ask now
                current["trial"], current["t0"] = trial, time.monotonic()
                try:
                    with journal_heartbeat(storage, trial, heartbeat_interval_s):
                        return tune_trial.run_trial(
                            trial, space, n_timesteps, run_dir / "trials", seeds, progress
                        )
                except tune_trial.TrialPruned as err:
                    raise optuna.TrialPruned(str(err)) from None
                except optuna.TrialPruned:
                    raise
                except BaseException as err:
                    interrupted = not isinstance(err, Exception)
                    trial.set_user_attr(
                        "error", "interrupted" if interrupted else error_reason(err)
                    )
                    raise

            study.optimize(objective, n_trials=1, catch=(Exception,))
        except BaseException:
            trial = current.get("trial")
            if trial is not None:  # SIGTERM: Optuna leaves the trial RUNNING
                frozen = study.get_trials(deepcopy=False)[trial.number]
                if frozen.state == TrialState.RUNNING:
                    study.tell(trial.number, state=TrialState.FAIL)
            raise
        finally:
            gate.close()
        _print_trial(study, current, space)


def _print_stale(stale: list[int], trials: list[Any]) -> None:
    retries = retried_as(trials)
    for number in stale:
        again = (
            f"retried as trial {retries[number]}"
            if number in retries
            else f"not retried again (its parameters failed {MAX_RETRY + 1} times)"
        )
        print(f"trial {number} fail: its worker stopped beating; {again}", flush=True)


def _print_trial(study: Any, current: dict[str, Any], space: Any) -> None:
    trial = current.get("trial")
    if trial is None:
        return
    t = study.get_trials(deepcopy=False)[trial.number]
    took = time.monotonic() - current["t0"]
    what = t.state.name.lower()
    if t.value is not None:
        what += f", validation {space.objective} {t.value:.4g}"
    if "error" in t.user_attrs:
        what += f": {t.user_attrs['error']}"
    print(f"trial {t.number} {what} ({took:.0f} s)", flush=True)

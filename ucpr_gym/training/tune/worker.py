"""The loop of one ``ucpr tune`` worker: count the study's trials and ask for a new one under
one lock (so the study ends with exactly ``--n-trials``), run it, record how it ended."""

from __future__ import annotations

import contextlib
import os
import socket
import time
from pathlib import Path
from typing import Any

import optuna
from optuna.trial import TrialState

from ucpr_gym.training.sb3.factory import error_reason
from ucpr_gym.training.tune import trial as tune_trial
from ucpr_gym.training.tune.storage import ask_lock

__all__ = ["fail_dead_local_trials", "run_worker", "sampler_pruner"]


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


def fail_dead_local_trials(study: Any, storage: Any) -> None:
    """RUNNING trials of workers on this host whose process is gone (killed) become FAIL.

    Only for the embedded journal file (one machine): hosts sharing a database may share a
    host name (containers), where another machine's live worker would look dead.
    """
    if getattr(storage, "engine", None) is not None:
        return
    host = socket.gethostname()
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        who, _, pid = str(t.user_attrs.get("worker", "")).rpartition(":")
        if who != host or not pid.isdigit() or _alive(int(pid)):
            continue
        storage.set_trial_user_attr(t._trial_id, "error", f"worker {who}:{pid} died")
        storage.set_trial_state_values(t._trial_id, TrialState.FAIL)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def run_worker(
    study: Any,
    storage: Any,
    space: Any,
    n_timesteps: int,
    seeds: list[int] | None,
    n_trials: int,
    run_dir: Path,
    timeout_s: float | None = None,
) -> None:
    """Run trials until the study has ``n_trials`` (every worker counts and asks under one
    lock) or, with ``timeout_s``, until that many seconds have passed (no new trial then).

    A trial that raises is FAIL with its error as the ``error`` attribute and the loop goes on;
    an interrupt (Ctrl-C, SIGTERM) fails the running trial (``error: interrupted``) and stops.
    """
    start = time.monotonic()
    current: dict[str, Any] = {}
    while timeout_s is None or time.monotonic() - start < timeout_s:
        gate = contextlib.ExitStack()
        gate.enter_context(ask_lock(storage, study.study_name, run_dir))
        try:
            fail_dead_local_trials(study, storage)
            if len(study.get_trials(deepcopy=False)) >= n_trials:
                return

            def objective(trial: Any, gate: contextlib.ExitStack = gate) -> float:
                gate.close()  # the trial exists: other workers may ask now
                current["trial"], current["t0"] = trial, time.monotonic()
                trial.set_user_attr("worker", tune_trial.worker_id())
                try:
                    return tune_trial.run_trial(
                        trial, space, n_timesteps, run_dir / "trials", seeds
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

"""Tune hyperparameters and reward weights with Optuna; many workers can share one study
(:func:`tune`; the command is ``ucpr tune``, :mod:`ucpr_gym.cli.tune`, whose docstring
describes the study, its storage and the report).

The command's parser reads its choices here, so this module imports no optional dependency at
module level; the rest of :mod:`ucpr_gym.training.tune` (Optuna, SB3) is imported by
:func:`tune` once it has checked that they are installed."""

from __future__ import annotations

import contextlib
import math
from pathlib import Path
from typing import Any

from ucpr_gym.durable import naming_file
from ucpr_gym.errors import CliError
from ucpr_gym.training.sb3.factory import TASKS, check_algo, check_env_id, require_extra
from ucpr_gym.training.sb3.native_vec import has_native_backend

__all__ = [
    "DEFAULT_HEARTBEAT_S",
    "DEFAULT_STEPS",
    "HEARTBEAT_RANGE_S",
    "PRUNERS",
    "SAMPLERS",
    "check_heartbeat_interval",
    "parse_seeds",
    "tune",
]

TUNE_EXTRA_HINT = "pip install 'ucpr_gym[tune]' (optuna, psycopg2-binary)"
SAMPLERS = ("tpe", "random")
PRUNERS = ("median", "halving", "none")
DEFAULT_STEPS = 20_000
#: Seconds between two heartbeats of a running trial (``--heartbeat-interval``), and its range.
DEFAULT_HEARTBEAT_S = 60.0
HEARTBEAT_RANGE_S = (0.1, 86_400.0)


def check_heartbeat_interval(seconds: float) -> float:
    """``seconds`` as a float if it is a finite number in :data:`HEARTBEAT_RANGE_S`, else a
    CliError naming the value."""
    lo, hi = HEARTBEAT_RANGE_S
    try:
        value = float(seconds)
    except (TypeError, ValueError):
        value = math.nan
    if isinstance(seconds, bool) or not lo <= value <= hi:  # NaN fails the comparison too
        raise CliError(
            f"--heartbeat-interval: expected seconds in [{lo:g}, {hi:g}], got {str(seconds)[:40]!r}"
        )
    return value


def parse_seeds(text: str) -> list[int]:
    """``"0-4"`` → [0, 1, 2, 3, 4]; ``"0,3,7-8"`` → [0, 3, 7, 8] (distinct, >= 0)."""
    seeds: list[int] = []
    for part in text.split(","):
        lo, sep, hi = part.strip().partition("-")
        try:
            a, b = int(lo), int(hi) if sep else int(lo)
        except ValueError:
            raise CliError(f"--seeds {text!r}: expected e.g. 0-4 or 0,2,5") from None
        if a < 0 or b < a or b - a > 10_000:
            raise CliError(f"--seeds {text!r}: ranges go from low to high, seeds >= 0")
        seeds.extend(range(a, b + 1))
    if len(set(seeds)) != len(seeds):
        raise CliError(f"--seeds {text!r} repeats a seed")
    return seeds


def _max_n_envs(space: Any) -> int:
    n = int(space.base.get("n_envs", 1))
    for p in space.params:
        if p.name == "n_envs":
            n = max([n, *(int(c) for c in p.choices)] if p.choices else [n, int(p.high)])
    return n


def tune(
    env_id: str,
    algo: str,
    n_trials: int | None = None,
    n_timesteps: int = DEFAULT_STEPS,
    storage: str | None = None,
    study_name: str | None = None,
    timeout: float | None = None,
    n_startup_trials: int = 5,
    sampler: str = "tpe",
    pruner: str = "median",
    space: Path | None = None,
    seeds: str | None = None,
    report: bool = False,
    log_folder: Path = Path("runs"),
    heartbeat_interval: float = DEFAULT_HEARTBEAT_S,
    progress: bool = False,
) -> str:
    """Run (or join) a study and return its report (``report``: only the report of an
    existing study). ``seeds`` (e.g. ``"0-4"``): one trial per training seed of the space's
    base config instead. A running trial beats every ``heartbeat_interval`` seconds; one that
    stops beating for three intervals (its worker was killed) is failed and its parameters
    retried (:mod:`ucpr_gym.training.tune.heartbeat`). Everything is checked before anything
    is written; a torn last line of the study's journal is dropped (a copy kept) on joining.
    ``progress``: each trial's training shows its step bar on stderr (``ucpr tune``'s default)."""
    env_id = check_env_id(env_id)
    heartbeat_interval = check_heartbeat_interval(heartbeat_interval)
    require_extra(("optuna",), TUNE_EXTRA_HINT)
    require_extra(("stable_baselines3", "torch"))
    # optional: stable_baselines3
    from ucpr_gym.training.tune.space import check_space, default_space_path, load_space
    from ucpr_gym.training.tune.storage import (  # optional: optuna
        SIGNATURE_ATTR,
        check_compatible,
        check_study_name,
        describe,
        existing_study,
        is_postgres,
        open_storage,
        open_study,
        probe_postgres,
        redacted,
    )

    check_algo(algo)  # (its framework is the base config's, checked with the space)
    if not has_native_backend(env_id):
        raise CliError(f"--env {env_id}: ucpr tune trains on the batched backend, which it lacks")
    seeds = parse_seeds(seeds) if seeds is not None else None
    name = check_study_name(
        study_name or f"{algo}-{env_id}" + ("-seeds" if seeds is not None else "")
    )
    if space is None and not default_space_path(algo, env_id).is_file():
        raise CliError(f"no shipped search space for {algo} on {env_id}; pass --space FILE")
    search = load_space(space or default_space_path(algo, env_id), env_id, algo)
    if seeds is not None:
        n_trials = len(seeds) if n_trials is None else n_trials
        if n_trials > len(seeds):
            raise CliError(f"--n-trials {n_trials} > the {len(seeds)} seeds of --seeds")
    elif n_trials is None and not report:
        raise CliError("--n-trials is required (the study's total over all workers)")
    top = max(seeds or [0]) + _max_n_envs(search)
    if top > search.validation_seed:
        raise CliError(
            f"training seeds reach {top - 1}, into the validation seeds from "
            f"{search.validation_seed}; use smaller --seeds"
        )
    if storage is not None and not is_postgres(storage):
        raise CliError(
            redacted(
                storage,
                f"--storage {storage!r}: expected postgresql://USER[:PASSWORD]@HOST[:PORT]/"
                "DATABASE (leave it out for the embedded journal file)",
            )
        )
    if storage is not None:
        probe_postgres(storage)
    for parent in (log_folder, *log_folder.parents):
        if parent.exists() and not parent.is_dir():
            raise CliError(f"-f/--log-folder {log_folder}: {parent} is not a directory")
    run_dir = log_folder / "tune" / name
    signature = {
        **search.signature(),
        "n_timesteps": n_timesteps,
        "seeds": seeds,
        "task": TASKS.get(env_id, env_id),
    }
    where = describe(storage, run_dir)
    study = existing_study(storage, run_dir, name)
    if report and study is not None:  # the study's own budget (-n need not be repeated)
        stored = study.user_attrs.get(SIGNATURE_ATTR) or {}
        n_timesteps = signature["n_timesteps"] = stored.get("n_timesteps", n_timesteps)
    if study is not None:
        check_compatible(study, signature, where)
    if report:
        if study is None:
            raise CliError(f"--report: no study {name!r} in {where}")
        return _report(study, search, run_dir, n_timesteps, seeds)
    check_space(search)

    import optuna  # optional: optuna

    from ucpr_gym.training.tune.worker import run_worker, sampler_pruner  # optional: optuna

    optuna.logging.set_verbosity(optuna.logging.ERROR)  # this command prints its own lines
    run_dir.mkdir(parents=True, exist_ok=True)
    # an OSError naming no file past here is an append to the journal (a trial's own errors
    # fail that trial): "File too large" or "No space left" names it
    with contextlib.nullcontext() if is_postgres(storage) else naming_file(where):
        db = open_storage(storage, run_dir, heartbeat_interval)
        optuna_sampler, optuna_pruner = sampler_pruner(sampler, pruner, n_startup_trials, seeds)
        study = open_study(db, where, name, signature, optuna_sampler, optuna_pruner)
        print(f"study {name!r} in {where}: {n_trials} trials of {n_timesteps} steps", flush=True)
        run_worker(
            study,
            db,
            search,
            n_timesteps,
            seeds,
            n_trials,
            run_dir,
            timeout,
            heartbeat_interval,
            progress,
        )
    return _report(study, search, run_dir, n_timesteps, seeds)


def _report(study: Any, space: Any, run_dir: Path, n_timesteps: int, seeds: Any) -> str:
    from ucpr_gym.training.tune.report import write_report  # optional: optuna

    return write_report(study, space, run_dir / "report", n_timesteps, seeds)

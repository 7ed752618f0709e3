"""Tune hyperparameters and reward weights with Optuna; many workers can share one study
(:func:`tune`; the command is ``ucpr tune``, :mod:`ucpr_gym.cli.tune`, whose docstring
describes the study, its storage and the report)."""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import yaml

from ucpr_gym.config_io import ConfigError
from ucpr_gym.errors import CliError
from ucpr_gym.training.sb3.factory import (
    TASKS,
    check_env_id,
    check_env_starts,
    load_hyperparams,
    require_extra,
)

__all__ = ["DEFAULT_STEPS", "PRUNERS", "SAMPLERS", "parse_seeds", "tune"]

TUNE_EXTRA_HINT = "pip install 'ucpr_gym[tune]' (optuna, psycopg2-binary)"
SAMPLERS = ("tpe", "random")
PRUNERS = ("median", "halving", "none")
DEFAULT_STEPS = 20_000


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


def _check_space(space: Any) -> None:
    """Build the base config with every parameter at its first value (low end / first choice)
    and start its env, so that a space that cannot train fails before anything is written."""
    values = {p.name: p.choices[0] if p.choices else p.low for p in space.params}
    for p in space.params:
        if p.distribution == "int":
            values[p.name] = int(p.low)
    section = space.config_section(values)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / space.base_path.name
        path.write_text(yaml.safe_dump({space.env_id: section}))
        try:
            load_hyperparams(path, space.algo, space.env_id)
        except (CliError, ConfigError) as err:
            raise ConfigError(f"{space.path}: {str(err).replace(str(path) + ': ', '')}") from None
    check_env_starts(space.env_id, section.get("env_kwargs") or {}, None, 0)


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
) -> str:
    """Run (or join) a study and return its report (``report``: only the report of an
    existing study). ``seeds`` (e.g. ``"0-4"``): one trial per training seed of the space's
    base config instead. Everything is checked before anything is written."""
    env_id = check_env_id(env_id)
    require_extra(("optuna",), TUNE_EXTRA_HINT)
    require_extra(("stable_baselines3", "torch"))
    from ucpr_gym.training.sb3.factory import algo_class
    from ucpr_gym.training.sb3.native_vec import has_native_backend
    from ucpr_gym.training.tune.space import default_space_path, load_space
    from ucpr_gym.training.tune.storage import (
        SIGNATURE_ATTR,
        check_compatible,
        check_study_name,
        describe,
        existing_study,
        is_postgres,
        open_storage,
        open_study,
        probe_postgres,
    )

    algo_class(algo)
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
            f"--storage {storage!r}: expected postgresql://USER[:PASSWORD]@HOST[:PORT]/"
            "DATABASE (leave it out for the embedded journal file)"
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
    _check_space(search)

    import optuna

    from ucpr_gym.training.tune.worker import run_worker, sampler_pruner

    optuna.logging.set_verbosity(optuna.logging.ERROR)  # this command prints its own lines
    run_dir.mkdir(parents=True, exist_ok=True)
    db = open_storage(storage, run_dir)
    optuna_sampler, optuna_pruner = sampler_pruner(sampler, pruner, n_startup_trials, seeds)
    study = open_study(db, where, name, signature, optuna_sampler, optuna_pruner)
    print(f"study {name!r} in {where}: {n_trials} trials of {n_timesteps} steps", flush=True)
    run_worker(study, db, search, n_timesteps, seeds, n_trials, run_dir, timeout)
    return _report(study, search, run_dir, n_timesteps, seeds)


def _report(study: Any, space: Any, run_dir: Path, n_timesteps: int, seeds: Any) -> str:
    from ucpr_gym.training.tune.report import write_report

    return write_report(study, space, run_dir / "report", n_timesteps, seeds)

"""Tune hyperparameters and reward weights with Optuna; many workers can share one study.

    ucpr tune --env UCPR-v0 --algo ppo --n-trials N [-n STEPS_PER_TRIAL] [--storage URL]
        [--study-name NAME] [--timeout S] [--n-startup-trials K] [--sampler tpe|random]
        [--pruner median|halving|none] [--space FILE] [--seeds 0-4] [--report] [-f runs]

(``python -m agents.tune ...`` in a repository checkout.) Each trial samples a config from the
search space (``configs/tune/<algo>_<task>.yaml``), trains it with ``ucpr train``'s code on the
batched backend, reports validation results to the pruner while it trains and stores its
metrics as user attributes. The study lives in ``<log-folder>/tune/<study>/study.journal``
(Optuna's JournalStorage, no server) or in PostgreSQL (``--storage postgresql://...``), where
workers on any number of machines join it by running the same command. ``--n-trials`` is the
study's total, however many workers join. ``--seeds 0-4`` trains the space's base config once
per training seed instead (Optuna's GridSampler over seeds). ``--report`` (and the end of a
run) writes ``report/best_config.yaml``, ``report/trials.csv`` and figures.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from ucpr_gym.cli.command import CliError, ErrorParser, positive_float, positive_int, run_guarded
from ucpr_gym.config_io import ConfigError
from ucpr_gym.training.sb3.factory import (
    ALGOS,
    TASKS,
    check_env_id,
    check_env_starts,
    load_hyperparams,
    require_extra,
)

__all__ = ["build_parser", "main", "parse_seeds"]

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


def _non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r:.40}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r:.40}")
    return value


def build_parser(prog: str = "ucpr tune") -> ErrorParser:
    """The command-line options of ``ucpr tune``."""
    parser = ErrorParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument("--env", required=True, help="environment id with a batched backend")
    parser.add_argument("--algo", required=True, help=f"SB3 algorithm: {', '.join(ALGOS)}")
    parser.add_argument(
        "--n-trials",
        type=positive_int,
        default=None,
        help="trials of the study in total, over all workers (default: the number of --seeds; "
        "required otherwise, except with --report)",
    )
    parser.add_argument(
        "-n",
        "--n-timesteps",
        type=positive_int,
        default=DEFAULT_STEPS,
        help="training steps per trial (PPO rounds up to whole rollouts)",
    )
    parser.add_argument(
        "--storage",
        default=None,
        help="postgresql://USER[:PASSWORD]@HOST[:PORT]/DATABASE shared by all workers "
        "(default: the embedded journal file <log-folder>/tune/<study>/study.journal)",
    )
    parser.add_argument(
        "--study-name",
        default=None,
        help="study (and run folder) name (default: <algo>-<env>, <algo>-<env>-seeds with --seeds)",
    )
    parser.add_argument(
        "--timeout",
        type=positive_float,
        default=None,
        help="start no new trial after S seconds (default: no limit)",
    )
    parser.add_argument(
        "--n-startup-trials",
        type=_non_negative_int,
        default=5,
        help="random trials before TPE models the space; trials before the median pruner prunes",
    )
    parser.add_argument("--sampler", choices=SAMPLERS, default="tpe", help="Optuna sampler")
    parser.add_argument(
        "--pruner",
        choices=PRUNERS,
        default="median",
        help="median: MedianPruner; halving: SuccessiveHalvingPruner; none: no pruning",
    )
    parser.add_argument(
        "--space",
        type=Path,
        default=None,
        help="search space YAML (default: the shipped configs/tune/<algo>_<task>.yaml)",
    )
    parser.add_argument(
        "--seeds",
        default=None,
        help="a many-seed run of the space's base config instead: one trial per training seed "
        "(e.g. 0-4 or 0,2,5; GridSampler)",
    )
    parser.add_argument(
        "--report", action="store_true", help="write the report of an existing study and exit"
    )
    parser.add_argument(
        "-f", "--log-folder", type=Path, default=Path("runs"), help="root of the run folders"
    )
    return parser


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


def run(args: argparse.Namespace) -> int:
    """The body of ``ucpr tune`` (everything is checked before anything is written)."""
    env_id = check_env_id(args.env)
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

    algo_class(args.algo)
    if not has_native_backend(env_id):
        raise CliError(f"--env {env_id}: ucpr tune trains on the batched backend, which it lacks")
    seeds = parse_seeds(args.seeds) if args.seeds is not None else None
    name = check_study_name(
        args.study_name or f"{args.algo}-{env_id}" + ("-seeds" if seeds is not None else "")
    )
    if args.space is None and not default_space_path(args.algo, env_id).is_file():
        raise CliError(f"no shipped search space for {args.algo} on {env_id}; pass --space FILE")
    space = load_space(args.space or default_space_path(args.algo, env_id), env_id, args.algo)
    n_trials = args.n_trials
    if seeds is not None:
        n_trials = len(seeds) if n_trials is None else n_trials
        if n_trials > len(seeds):
            raise CliError(f"--n-trials {n_trials} > the {len(seeds)} seeds of --seeds")
    elif n_trials is None and not args.report:
        raise CliError("--n-trials is required (the study's total over all workers)")
    top = max(seeds or [0]) + _max_n_envs(space)
    if top > space.validation_seed:
        raise CliError(
            f"training seeds reach {top - 1}, into the validation seeds from "
            f"{space.validation_seed}; use smaller --seeds"
        )
    if args.storage is not None and not is_postgres(args.storage):
        raise CliError(
            f"--storage {args.storage!r}: expected postgresql://USER[:PASSWORD]@HOST[:PORT]/"
            "DATABASE (leave it out for the embedded journal file)"
        )
    if args.storage is not None:
        probe_postgres(args.storage)
    for parent in (args.log_folder, *args.log_folder.parents):
        if parent.exists() and not parent.is_dir():
            raise CliError(f"-f/--log-folder {args.log_folder}: {parent} is not a directory")
    run_dir = args.log_folder / "tune" / name
    signature = {
        **space.signature(),
        "n_timesteps": args.n_timesteps,
        "seeds": seeds,
        "task": TASKS.get(env_id, env_id),
    }
    where = describe(args.storage, run_dir)
    study = existing_study(args.storage, run_dir, name)
    if args.report and study is not None:  # the study's own budget (-n need not be repeated)
        stored = study.user_attrs.get(SIGNATURE_ATTR) or {}
        args.n_timesteps = signature["n_timesteps"] = stored.get("n_timesteps", args.n_timesteps)
    if study is not None:
        check_compatible(study, signature, where)
    if args.report:
        if study is None:
            raise CliError(f"--report: no study {name!r} in {where}")
        return _report(study, space, run_dir, args, seeds)
    _check_space(space)

    import optuna

    from ucpr_gym.training.tune.worker import run_worker, sampler_pruner

    optuna.logging.set_verbosity(optuna.logging.ERROR)  # this command prints its own lines
    run_dir.mkdir(parents=True, exist_ok=True)
    storage = open_storage(args.storage, run_dir)
    sampler, pruner = sampler_pruner(args.sampler, args.pruner, args.n_startup_trials, seeds)
    study = open_study(storage, where, name, signature, sampler, pruner)
    print(f"study {name!r} in {where}: {n_trials} trials of {args.n_timesteps} steps", flush=True)
    run_worker(study, storage, space, args.n_timesteps, seeds, n_trials, run_dir, args.timeout)
    return _report(study, space, run_dir, args, seeds)


def _report(study: Any, space: Any, run_dir: Path, args: argparse.Namespace, seeds: Any) -> int:
    from ucpr_gym.training.tune.report import write_report

    print(write_report(study, space, run_dir / "report", args.n_timesteps, seeds), flush=True)
    return 0


def main(argv: Sequence[str] | None = None, prog: str = "ucpr tune") -> int:
    """Run the command with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    return run_guarded(lambda: run(args), parser.prog)


if __name__ == "__main__":
    sys.exit(main())

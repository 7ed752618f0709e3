"""Tune hyperparameters and reward weights with Optuna; many workers can share one study.

    ucpr tune --env UCPR-v0 --algo ppo --n-trials N [-n STEPS_PER_TRIAL] [--storage URL]
        [--study-name NAME] [--timeout S] [--n-startup-trials K] [--sampler tpe|random]
        [--pruner median|halving|none] [--space FILE] [--seeds 0-4] [--report] [-f runs]
        [--heartbeat-interval S]

(``python -m agents.tune ...`` in a repository checkout; the library function is
:func:`ucpr_gym.training.tune.study.tune`.) Each trial samples a config from the
search space (``configs/tune/<algo>_<task>.yaml``), trains it with ``ucpr train``'s code on the
batched backend, reports validation results to the pruner while it trains and stores its
metrics as user attributes. The study lives in ``<log-folder>/tune/<study>/study.journal``
(Optuna's JournalStorage, no server) or in PostgreSQL (``--storage postgresql://...``), where
workers on any number of machines join it by running the same command. ``--n-trials`` is the
study's total, however many workers join. ``--seeds 0-4`` trains the space's base config once
per training seed instead (Optuna's GridSampler over seeds). ``--report`` (and the end of a
run) writes ``report/best_config.yaml``, ``report/trials.csv`` and figures.

A running trial beats every ``--heartbeat-interval`` seconds (Optuna's heartbeat in PostgreSQL,
a ``heartbeat`` trial attribute in the journal). A trial that stops beating for three intervals
(its worker was killed) is failed by the next worker, which queues its parameters again (up to
3 retries); the failed trial then does not count toward ``--n-trials``, and a worker whose
budget is used waits for the trials still running before it reports. A journal whose last line
was torn by a crash mid-write is repaired when a worker opens it: the torn record is dropped,
the file as found is kept as ``study.journal.torn-<time>-<pid>``, and one line says so.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from ucpr_gym.cli.command import ErrorParser, positive_float, positive_int, run_guarded
from ucpr_gym.errors import CliError
from ucpr_gym.training.sb3.factory import ALGOS
from ucpr_gym.training.tune.study import (
    DEFAULT_HEARTBEAT_S,
    DEFAULT_STEPS,
    PRUNERS,
    SAMPLERS,
    check_heartbeat_interval,
    tune,
)

__all__ = ["build_parser", "main", "run"]


def _non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r:.40}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r:.40}")
    return value


def _heartbeat_interval(text: str) -> float:
    try:
        return check_heartbeat_interval(text)
    except CliError as err:
        raise argparse.ArgumentTypeError(str(err).split(": ", 1)[1]) from None


def build_parser(prog: str = "ucpr tune") -> ErrorParser:
    """The command-line options of ``ucpr tune``."""
    parser = ErrorParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument("--env", required=True, help="environment id with a batched backend")
    parser.add_argument(
        "--algo",
        required=True,
        help=f"algorithm: {', '.join(ALGOS)} (its framework, sb3 or sbx, is the base config's "
        "framework:, sb3 when it names none)",
    )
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
    parser.add_argument(
        "--heartbeat-interval",
        type=_heartbeat_interval,
        default=DEFAULT_HEARTBEAT_S,
        metavar="S",
        help="seconds between two heartbeats of a running trial (default %(default)g); a trial "
        "silent for 3*S (its worker was killed) is failed by the next worker and its "
        "parameters retried, and it does not count toward --n-trials. A journal's torn last "
        "line (a crash mid-write) is dropped when a worker opens it, a copy kept beside it",
    )
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress bar of each trial's training (on stderr; the trial lines stay)",
    )
    return parser


def main(argv: Sequence[str] | None = None, prog: str = "ucpr tune") -> int:
    """Run the command with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    return run_guarded(lambda: run(args), parser.prog)


def run(args: argparse.Namespace) -> int:
    """The body of ``ucpr tune``: :func:`~ucpr_gym.training.tune.study.tune`."""
    report = tune(
        args.env,
        args.algo,
        args.n_trials,
        args.n_timesteps,
        args.storage,
        args.study_name,
        args.timeout,
        args.n_startup_trials,
        args.sampler,
        args.pruner,
        args.space,
        args.seeds,
        args.report,
        args.log_folder,
        args.heartbeat_interval,
        progress=not args.no_progress,
    )
    print(report, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

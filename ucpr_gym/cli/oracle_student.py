"""A residual on a cascade distilled from the privileged oracle (teacher-student DAgger).

    ucpr oracle-student [--config configs/agents/ppo_ucpr_student.yaml]
        [--seed 0 | --seeds 0,1000,2000,3000,4000] [--episodes 60] [--dagger 3]
        [--dagger-episodes 30] [--epochs 30] [--lr 1e-3] [--ridge 1e-3] [-f runs] [--no-progress]

(``python -m agents.oracle_student`` in a repository checkout; the library function is
:func:`ucpr_gym.training.oracle.student.train_students`.)

The ``oracle`` of ``UCPR-v0`` knows the episode's true parameters; a deployable policy does
not, but it sees the observation history, from which they can be inferred (measured by
``scripts/ucpr_residual_probe.py``). The *student* is an SB3 PPO policy that sees the last
``frame_stack`` observations and acts as a residual on the ``cascade``
(``residual_on: cascade``) or on the ``calibrating_cascade`` (``residual_on:
calibrating_cascade``, the cascade with the online mast calibration); its label at every
visited state is the oracle's action minus the base controller's (clipped to the action
range), so base + student is the oracle wherever the student is exact. Round 0 lets the base
drive alone (the student's starting point), each DAgger round lets base + student drive and
labels the states it visits (Ross et al., 2011); the student is refitted on everything
collected (MSE of the Gaussian mean, the action ``predict(deterministic=True)`` returns).
Not the oracle: driving with it, the cascade's integrators wind up on errors they never act
on (its target drifts away from the oracle's, labels saturate and depend on that hidden
state: measured validation MSE 0.99 vs 0.012 on the fit). The result is an ordinary PPO run
folder with ``frame_stack`` and ``residual_on`` in ``config.yml``: ``agents.evaluate
--model`` scores it, ``agents.train --resume RUN --config <its config>`` could fine-tune it.

Episode seeds are ``seed … seed + episodes + dagger · dagger_episodes − 1``, below the
validation seeds (5000) and the held-out ones (10000+). Writes ``<log-folder>/student/
UCPR-v0_<k>/`` with ``model.zip``, ``vecnormalize.npz``/``.pkl``, ``config.yml``,
``command.txt`` and ``imitation.csv`` (per round: samples, train/validation MSE, RMS
tracking error of the episodes collected).
"""

from __future__ import annotations

import shlex
import sys
from collections.abc import Sequence
from pathlib import Path

from ucpr_gym.cli.command import ErrorParser, positive_int, run_guarded
from ucpr_gym.cli.train import seeds_arg
from ucpr_gym.training.oracle.student import (
    DEFAULT_CONFIG,
    RIDGE,
    train_students,
)

__all__ = ["build_parser", "main"]


def build_parser(prog: str = "python -m ucpr_gym.cli.oracle_student") -> ErrorParser:
    parser = ErrorParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument(
        "--config", type=Path, default=DEFAULT_CONFIG, help="PPO config YAML (default: %(default)s)"
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=0,
        help="first episode seed (and torch's) (default: %(default)s)",
    )
    parser.add_argument(
        "--seeds",
        type=seeds_arg,
        default=None,
        metavar="0,1000|0-4",
        help="one run per seed (their episode seeds must not overlap), one after the other; "
        "prints the run folders (default: one run, --seed)",
    )
    parser.add_argument(
        "--episodes",
        type=positive_int,
        default=60,
        help="episodes the base controller drives alone (default: %(default)s)",
    )
    parser.add_argument(
        "--dagger",
        type=int,
        default=3,
        help="DAgger rounds (0: oracle only) (default: %(default)s)",
    )
    parser.add_argument(
        "--dagger-episodes",
        type=positive_int,
        default=30,
        help="episodes per DAgger round (default: %(default)s)",
    )
    parser.add_argument(
        "--epochs", type=positive_int, default=30, help="passes per round (default: %(default)s)"
    )
    parser.add_argument(
        "--lr", type=float, default=1e-3, help="Adam learning rate (default: %(default)s)"
    )
    parser.add_argument(
        "--ridge",
        type=float,
        default=RIDGE,
        help="ridge penalty per sample of a linear student (net_arch: [], fitted in closed "
        "form; other networks are fitted by Adam; default: %(default)s)",
    )
    parser.add_argument(
        "--teacher-forget",
        type=lambda text: tuple(g for g in text.split(",") if g),
        default=(),
        metavar="GROUP[,GROUP]",
        help="groups of the oracle's knowledge its labels are planned without (of robot, "
        "payload, cable, winch_lag, mast_angle, mast_height, vibration; default: none), e.g. "
        "vibration: a teacher that does not cancel the winch vibration",
    )
    parser.add_argument(
        "-f",
        "--log-folder",
        type=Path,
        default=Path("runs"),
        help="runs go to LOG_FOLDER/student/UCPR-v0_<k> (default: %(default)s)",
    )
    parser.add_argument(
        "--no-progress", action="store_true", help="no progress bars (on stderr by default)"
    )
    return parser


def main(
    argv: Sequence[str] | None = None, prog: str = "python -m ucpr_gym.cli.oracle_student"
) -> int:
    """Run the command with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    command = shlex.join([*prog.split(), *argv])

    def body() -> int:
        seeds = [args.seed] if args.seeds is None else args.seeds
        runs = train_students(
            args.config,
            seeds,
            args.episodes,
            args.dagger,
            args.dagger_episodes,
            args.epochs,
            args.log_folder,
            args.lr,
            command,
            ridge=args.ridge,
            teacher_forget=args.teacher_forget,
            progress=not args.no_progress,
        )
        for run in runs:
            print(f"run saved to {run}", flush=True)
        return 0

    return run_guarded(body, parser.prog)


if __name__ == "__main__":
    sys.exit(main())

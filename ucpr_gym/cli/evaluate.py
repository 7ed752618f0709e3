"""Evaluate trained models and every scripted baseline on the same held-out seeds.

    ucpr evaluate --env UCPR-v0 [--model [LABEL=]RUN [RUN ...] ...] [--baselines all]
        [--episodes 20] [--seed 10000] --out DIR [--env-kwargs key=value ...] [--video]
        [--backend {pybullet,batched}] [--split {train,test,validation}] [--no-progress]
        [--leaderboard docs/results/leaderboard_<env id>.csv [--policy-name NAME]]

(``python -m agents.evaluate ...`` in a repository checkout; the library function is
:func:`ucpr_gym.training.evaluate.models.evaluate`.) Each ``--model`` is one policy
with one run folder per training seed (``model.zip`` files and ``pretrained:<name>`` work too);
``LABEL=`` on its first value names the row. Per policy and metric: the IQM across training
seeds of each seed's mean over the episodes, with a 95 % stratified-bootstrap CI across seeds
(:mod:`ucpr_gym.evaluation.intervals`); a scripted baseline or a single run folder gets the mean
with a bootstrap CI over episodes instead, and the tables say which. Writes ``DIR/results.csv``
(per policy), ``DIR/seeds.csv`` (per run), ``DIR/episodes.csv`` (per episode), ``DIR/results.md``
(env id, env kwargs, seeds, split, episodes, backend, command, the tables; with an ``oracle``
baseline the share of headroom closed) and PNG figures (:mod:`ucpr_gym.figures.evaluation`).
``--video`` writes an mp4 of the first episode of each policy. Seeds ``seed … seed+episodes−1``
(default from 10,000) are disjoint from the training seeds of ``ucpr train``. ``--backend
batched`` runs the models on the env id's batched backend (its ``vector_entry_point``, one
robot) instead of the PyBullet env; scripted baselines need the PyBullet env.

On ``UCPR-Masts-v1`` the episodes run on the ``--split`` layouts (default ``test``), one
layout per episode (:mod:`ucpr_gym.training.evaluate.masts`); ``episodes.csv`` records each
episode's ``layout`` (bank index). Masts envs also get ``masts.md`` (collision-free, whole
loops, success, min clearance, slack steps, ripple, mast travel, compute per decision, with the
same intervals) and the masts figures (clearance, mast angles and heights over time, cables and
obstacles in 3-D).

``--leaderboard FILE`` also adds or replaces each evaluated policy's row in the task's
leaderboard file (:mod:`ucpr_gym.evaluation.leaderboard`: its columns and protocol; a learned
policy needs >= 5 run folders; an evaluation off the protocol is refused before it runs);
``--policy-name`` names the row when one policy is evaluated. A progress bar per policy goes
to stderr (``--no-progress``: none); stdout carries only the tables.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path

from ucpr_gym.cli.command import ErrorParser, run_guarded
from ucpr_gym.training.evaluate.masts import SPLITS
from ucpr_gym.training.evaluate.models import (
    BASELINE_NAMES,
    DEFAULT_EPISODES,
    DEFAULT_EVAL_SEED,
    evaluate,
)
from ucpr_gym.training.evaluate.policies import BATCHED
from ucpr_gym.training.sb3.factory import parse_env_kwargs

__all__ = ["build_parser", "main", "run"]


def build_parser(prog: str = "ucpr evaluate") -> ErrorParser:
    """The command-line options of ``ucpr evaluate``."""
    names = "; ".join(f"{env}: {', '.join(b)}" for env, b in BASELINE_NAMES.items())
    parser = ErrorParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument(
        "--env", required=True, help="environment id: UCPR-v0, UCPR-Masts-v0 or UCPR-Masts-v1"
    )
    parser.add_argument(
        "--model",
        nargs="+",
        action="append",
        default=[],
        metavar="[LABEL=]RUN",
        help="one policy: its run folders, one per training seed (or model.zip files, or "
        "pretrained:<name>), reported as the IQM with a 95 %% CI across them; LABEL= on the "
        "first names the row (repeatable: one policy each; default: no model, baselines only; "
        "`ucpr pretrained` lists the shipped agents)",
    )
    parser.add_argument(
        "--baselines",
        default=None,
        help=f"'all', 'none' or a comma-separated list of scripted baselines ({names}; "
        "default: all, none with --backend batched)",
    )
    parser.add_argument(
        "--episodes",
        type=int,
        default=DEFAULT_EPISODES,
        help="episodes per policy, on seeds seed … seed+episodes−1",
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=DEFAULT_EVAL_SEED,
        help="first evaluation seed (held out: training uses seeds below it)",
    )
    parser.add_argument(
        "--out", type=Path, required=True, help="output folder (results.csv, .md, plots)"
    )
    parser.add_argument(
        "--env-kwargs",
        nargs="*",
        default=None,
        metavar="KEY=VALUE",
        help="environment arguments, values parsed as YAML; a bare --env-kwargs evaluates "
        "every model on the env's defaults (default: the models' env_kwargs from config.yml, "
        "else the env's defaults)",
    )
    parser.add_argument(
        "--video",
        action="store_true",
        help="also write an mp4 of each policy's first episode (needs the video extra)",
    )
    parser.add_argument(
        "--split",
        choices=SPLITS,
        default=None,
        help="scenario-bank split of the layouts (UCPR-Masts-v1 only; default: test, one "
        "layout per episode)",
    )
    parser.add_argument(
        "--backend",
        choices=("pybullet", BATCHED),
        default="pybullet",
        help="pybullet: the single PyBullet env; batched: the env id's batched backend (its "
        "vector_entry_point), one robot",
    )
    parser.add_argument(
        "--leaderboard",
        type=Path,
        default=None,
        metavar="CSV",
        help="also add or replace each policy's row in this leaderboard file, e.g. "
        "docs/results/leaderboard_UCPR-v0.csv (the evaluation must follow its protocol)",
    )
    parser.add_argument(
        "--policy-name",
        default=None,
        metavar="NAME",
        help="the leaderboard row's name, when one policy is evaluated (default: its label)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    return parser


def main(argv: Sequence[str] | None = None, prog: str = "ucpr evaluate") -> int:
    """Run the command with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    args.command = shlex.join([*prog.split(), *argv])
    if args.policy_name is not None and args.leaderboard is None:
        parser.error("--policy-name names a leaderboard row: give --leaderboard too")
    if args.baselines is None:
        args.baselines = "none" if args.backend == BATCHED else "all"
    return run_guarded(lambda: run(args), parser.prog)


def run(args: argparse.Namespace) -> int:
    """The body of ``ucpr evaluate``: :func:`~ucpr_gym.training.evaluate.models.evaluate`."""
    summary = evaluate(
        args.env,
        args.out,
        args.model,
        args.baselines,
        args.episodes,
        args.seed,
        None if args.env_kwargs is None else parse_env_kwargs(args.env_kwargs),
        args.video,
        args.split,
        args.backend,
        args.command,
        args.leaderboard,
        args.policy_name,
        not args.no_progress,
    )
    print(summary)
    print(f"results: {args.out / 'results.md'}")
    if args.leaderboard is not None:
        print(f"leaderboard: {args.leaderboard}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

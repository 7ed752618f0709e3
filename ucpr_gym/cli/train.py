"""Train an SB3 agent on a UCPR environment from an rl-zoo3-style hyperparameter YAML.

    ucpr train --env UCPR-v0 --algo ppo [--framework sb3|sbx] [--config FILE] [-n N]
        [--seed S | --seeds 0-4]
        [-f runs] [--n-envs K] [--vec-env {native,dummy,subproc}] [--env-kwargs key=value ...]
        [--eval-freq N] [--eval-episodes N] [--save-freq N] [--resume RUN_DIR_OR_MODEL]

(``python -m agents.train ...`` in a repository checkout; the library functions are
:func:`~ucpr_gym.training.sb3.train.train` and :func:`~ucpr_gym.training.sb3.train.train_seeds`.)
Each run writes ``<log-folder>/<algo>/<env>_<k>/``: ``model.zip``, ``vecnormalize.pkl`` and
``vecnormalize.npz`` (when normalising; loading reads the ``.npz``), for an SBX run whose
actor the actor file expresses also ``actor.json`` + ``actor.npz`` (what ``ucpr evaluate``
runs, with nothing unpickled: :mod:`ucpr_gym.training.sb3.numpy_actor`),
``config.yml`` (the resolved settings and ``n_timesteps_trained``, the steps actually taken:
PPO rounds ``-n`` up to whole rollouts of ``n_steps × n_envs``), ``command.txt``,
``checkpoints/`` (``model_<steps>_steps.zip`` every ``--save-freq`` steps, default the config's
``save_freq``, else 50k; empty before), Monitor CSVs in ``monitor/`` and TensorBoard logs in
``tb/``; with ``--eval-freq N`` > 0 (the default) and at least N steps trained, also
``evaluations.npz`` and ``best_model.zip`` (EvalCallback; TensorBoard then also gets the task
metrics of its episodes, :mod:`ucpr_gym.training.task_metrics`). Training
seeds are ``seed … seed+n_envs−1``; the EvalCallback uses ``seed + 1000``; ``ucpr evaluate``
defaults to held-out seeds from 10,000. ``--seeds 0-4`` (or ``0,2,5``) trains one such run per
seed, one after the other, each with the ``--seed`` command in its ``command.txt``.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path

from ucpr_gym.cli.command import ErrorParser, positive_int, run_guarded
from ucpr_gym.config_io import load_yaml
from ucpr_gym.training.sb3.factory import (
    ALGOS,
    FRAMEWORK_ALGOS,
    FRAMEWORKS,
    VEC_ENVS,
    parse_env_kwargs,
    require_extra,
)
from ucpr_gym.training.sb3.native_vec import NATIVE
from ucpr_gym.training.sb3.seeds import parse_seeds

__all__ = ["build_parser", "main", "seeds_arg"]


def seeds_arg(text: str) -> list[int]:
    """argparse type of ``--seeds``: :func:`~ucpr_gym.training.sb3.seeds.parse_seeds`."""
    try:
        return parse_seeds(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err).removeprefix("--seeds: ")) from None


def build_parser(prog: str = "ucpr train") -> ErrorParser:
    """The command-line options of :func:`~ucpr_gym.training.sb3.train.train` (shared by
    ``ucpr train``)."""
    parser = ErrorParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument(
        "--env", required=True, help="environment id: UCPR-v0, UCPR-Masts-v0 or UCPR-Masts-v1"
    )
    parser.add_argument("--algo", required=True, help=f"algorithm: {', '.join(ALGOS)}")
    parser.add_argument(
        "--framework",
        choices=FRAMEWORKS,
        default=None,
        help="sb3: Stable-Baselines3 (torch; "
        + ", ".join(FRAMEWORK_ALGOS["sb3"])
        + "); sbx: SBX, Stable Baselines Jax (the jax extra; "
        + ", ".join(FRAMEWORK_ALGOS["sbx"])
        + ") (default: the config's framework, else sb3)",
    )
    parser.add_argument(
        "--config",
        type=Path,
        default=None,
        help="hyperparameter YAML (default: the shipped configs/agents/<algo>_<task>.yaml)",
    )
    parser.add_argument(
        "-n",
        "--n-timesteps",
        type=positive_int,
        default=None,
        help="environment steps to train (default: the config's n_timesteps); PPO rounds up to "
        "whole rollouts of n_steps × n_envs (-n 2000 trains 2048 steps with ppo_ucpr.yaml), "
        "off-policy algorithms to a multiple of n_envs; config.yml records both numbers",
    )
    seeds = parser.add_mutually_exclusive_group()
    seeds.add_argument(
        "--seed", type=int, default=0, help="training seeds are seed … seed+n_envs−1"
    )
    seeds.add_argument(
        "--seeds",
        type=seeds_arg,
        default=None,
        metavar="0-4|0,2,5",
        help="train one run per seed (a range LOW-HIGH, a comma list, or both: 0-2,10), one "
        "after the other; prints the run folders (default: one run, --seed)",
    )
    parser.add_argument(
        "-f", "--log-folder", type=Path, default=Path("runs"), help="root of the run folders"
    )
    parser.add_argument(
        "--n-envs",
        type=positive_int,
        default=None,
        help="parallel training envs (default: the config's n_envs, else 1)",
    )
    parser.add_argument(
        "--vec-env",
        choices=(NATIVE, *VEC_ENVS),
        default=None,
        help="native: the env id's batched backend (its vector_entry_point) through the SB3 "
        "adapter; dummy: all envs in this process; subproc: one process per env (default: "
        "native where the env id has a batched backend and no residual_on, else dummy)",
    )
    parser.add_argument(
        "--env-kwargs",
        nargs="*",
        default=None,
        metavar="KEY=VALUE",
        help="environment arguments, values parsed as YAML (e.g. speed=4); they override the "
        "config's env_kwargs (default: none)",
    )
    parser.add_argument(
        "--eval-freq", type=int, default=10_000, help="evaluate every N steps (0: off)"
    )
    parser.add_argument(
        "--eval-episodes",
        type=positive_int,
        default=5,
        help="episodes per evaluation (seeds from seed+1000)",
    )
    parser.add_argument(
        "--save-freq",
        type=positive_int,
        default=None,
        help="save a checkpoint every N env steps (default: the config's save_freq, else 50000)",
    )
    parser.add_argument(
        "--resume",
        type=Path,
        default=None,
        help="continue training a saved run folder, model.zip or pretrained:<name> (a shipped "
        "agent) (default: a new model)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("-v", "--verbose", type=int, default=0, help="SB3 verbosity (0, 1, 2)")
    return parser


def main(argv: Sequence[str] | None = None, prog: str = "ucpr train") -> int:
    """Run the command with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    command = shlex.join([*prog.split(), *argv])

    def body() -> int:
        require_extra(("stable_baselines3", "torch"))
        from ucpr_gym.training.sb3.train import train, train_seeds  # optional: stable_baselines3

        common = {
            "n_timesteps": args.n_timesteps,
            "log_folder": args.log_folder,
            "vec_env": args.vec_env,
            "env_kwargs": parse_env_kwargs(args.env_kwargs),
            "eval_freq": args.eval_freq,
            "eval_episodes": args.eval_episodes,
            "save_freq": args.save_freq,
            "resume": args.resume,
            "progress_bar": not args.no_progress,
            "verbose": args.verbose,
            "framework": args.framework,
        }
        if args.seeds is None:
            run = train(
                args.env,
                args.algo,
                args.config,
                seed=args.seed,
                n_envs=args.n_envs,
                command=command,
                **common,
            )
            _print_done(run)
            return 0
        runs = train_seeds(
            args.env, args.algo, args.seeds, args.config, args.n_envs, command, **common
        )
        for run in runs:
            _print_done(run)
        print(
            f"{len(runs)} runs (seeds {', '.join(map(str, args.seeds))}): "
            + " ".join(map(str, runs))
        )
        print(
            "evaluate them as one policy: "
            + shlex.join(["ucpr", "evaluate", "--env", args.env, "--model", *map(str, runs)])
            + " --out DIR"
        )
        return 0

    return run_guarded(body, parser.prog)


def _print_done(run: Path) -> None:
    cfg = load_yaml(run / "config.yml")
    asked, taken = cfg["n_timesteps"], cfg["n_timesteps_trained"]
    note = "" if asked == taken else f" (asked for {asked}; PPO trains whole rollouts)"
    if asked != taken and cfg["algo"] != "ppo":
        note = f" (asked for {asked}; steps come in multiples of n_envs)"
    print(f"trained {taken} steps{note}; run saved to {run}")


if __name__ == "__main__":
    sys.exit(main())

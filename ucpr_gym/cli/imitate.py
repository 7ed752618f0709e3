"""Distil a scripted baseline into an SB3 PPO policy: behaviour cloning, then DAgger.

    ucpr imitate --env UCPR-Masts-v0 [--expert mast_planner] [--config FILE]
        [--episodes 60] [--dagger 2] [--dagger-episodes 30] [--epochs 30] [--seed 0]
        [-f runs] [--env-kwargs key=value ...] [--layouts FIRST-LAST] [--expert-data FILE]
        [--obs-std-floor 0.1] [--action-grid {none,expert}] [--backend {pybullet,batched}]
        [--num-envs 32] [--no-progress]

(``python -m agents.imitate ...`` in a repository checkout; the library function is
:func:`ucpr_gym.training.imitation.distil.imitate`.)
The expert (a scripted baseline of the env, by name) drives ``--episodes`` episodes; the
policy is fitted to its actions (mean-squared error of the Gaussian mean, the action
``predict(deterministic=True)`` returns). Each DAgger round then lets the *policy* drive
``--dagger-episodes`` episodes, labels every state it visits with the expert's action,
aggregates and refits (Ross et al., 2011), so the policy learns to recover from its own
mistakes, not only the expert's states. The network, its initial log-std and the
observation normalisation follow the PPO config (default ``configs/agents/ppo_<task>.yaml``),
so the result is an ordinary PPO run folder: ``ucpr evaluate --model`` scores it and
``ucpr train --algo ppo --resume`` fine-tunes it with reinforcement learning.

``--backend batched`` (the default where the env id has a batched backend: ``UCPR-v0``,
``UCPR-Masts-v0``, ``UCPR-Masts-v1``) runs the expert's and the DAgger rounds' episodes on
the id's native vector env, ``--num-envs`` at a time, with the expert built on it (one row
per sub-env): the same episodes, observations and expert actions as ``--backend pybullet``
(the PyBullet env, one episode at a time; ``tests/training/test_imitate_batched.py``). The
``oracle`` of ``UCPR-v0`` reads one env's episode and runs on ``pybullet`` only (its
default there).

Writes ``<log-folder>/bc/<env>_<k>/``: ``model.zip``, ``vecnormalize.pkl``/``.npz`` (observation
statistics of the expert's episodes), ``config.yml``, ``command.txt`` and ``imitation.csv``
(per round: samples, train/validation loss, return and success of the episodes collected).
The critic is then fitted to the discounted returns of all collected episodes (rewards
normalised as VecNormalize would), so that PPO fine-tuning does not start from a random
critic.
Episode seeds are ``seed, seed+1, …`` and must stay below the held-out evaluation seeds
(10,000). On a scenario-bank env (``UCPR-Masts-v1``) ``--layouts FIRST-LAST`` makes the
episode of seed ``e`` replay train layout ``FIRST + e mod (LAST − FIRST + 1)`` (bank order at
the env's difficulty), so layouts outside the range — validation layouts, which ``ucpr
evaluate --split train`` reads from layout 0 on — never reach training. A run that collects
expert episodes writes them to ``expert_rollouts.npz``; ``--expert-data FILE`` reuses the
first ``--episodes`` of such a file (same env, kwargs, expert and layouts) instead of
collecting them, so several training seeds share one set of expert data.

Where the config normalises observations, their mean and variance are those of the expert's
episodes, with every entry's std floored at ``--obs-std-floor`` (observation units; the
envs already scale every entry to order 1). Without the floor an entry the expert hardly
varies is blown up: on ``UCPR-Masts-v1`` the expert moved the first mast's angle in 2 of 400
episodes, so that entry's std was 2e-3 (1e-4, the sensor noise, without those 2) and the
clone's own small errors of that mast reached it as inputs of many σ (clipped at ±10). On
those 400 episodes the seed-0 clone completed 40 % of 40 validation loops with the floor
(0.1), none without it (docs/results/history.md).

``--action-grid expert`` snaps the policy's action to the grid the expert's actions lie on
(``mast_route``: 19 angles × 21 heights over each mast's travel), in the DAgger rounds and
wherever the run folder is evaluated (``config.yml`` records it: ``action_grid``). A
continuous clone of that piecewise-constant planner moves the masts a little at every
decision; the tension ripple this causes slackened cables in most failed episodes
(:mod:`ucpr_gym.training.sb3.action_grid`, docs/results/history.md). ``ucpr train --resume``
fine-tunes the continuous policy and leaves the grid out.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ucpr_gym.cli.command import CliError, ErrorParser, positive_int, run_guarded
from ucpr_gym.training.imitation.backends import BACKENDS, BATCHED_ENVS
from ucpr_gym.training.imitation.distil import ACTION_GRIDS, OBS_STD_FLOOR, imitate
from ucpr_gym.training.sb3.factory import parse_env_kwargs

__all__ = ["build_parser", "layout_range", "main"]


def build_parser(prog: str = "ucpr imitate") -> ErrorParser:
    """The command-line options of ``ucpr imitate``."""
    parser = ErrorParser(prog=prog, description=__doc__.splitlines()[0])
    parser.add_argument("--env", required=True, help="environment id, e.g. UCPR-Masts-v0")
    parser.add_argument(
        "--expert",
        default=None,
        help=(
            "scripted baseline to imitate (default: the strongest that runs on the batched "
            "backend: calibrating_cascade / mast_planner / mast_route)"
        ),
    )
    parser.add_argument(
        "--config",
        type=Path,
        default=None,
        help="PPO hyperparameter YAML (default: the shipped configs/agents/ppo_<task>.yaml)",
    )
    parser.add_argument("--episodes", type=positive_int, default=60, help="expert-driven episodes")
    parser.add_argument("--dagger", type=int, default=2, help="DAgger rounds (0: plain BC)")
    parser.add_argument(
        "--dagger-episodes",
        type=positive_int,
        default=30,
        help="policy-driven episodes per DAgger round",
    )
    parser.add_argument(
        "--epochs", type=positive_int, default=30, help="passes over the aggregated data per round"
    )
    parser.add_argument("--lr", type=float, default=1e-3, help="Adam learning rate")
    parser.add_argument(
        "--seed", type=int, default=0, help="episode seeds are seed, seed+1, … (below 10000)"
    )
    parser.add_argument(
        "-f", "--log-folder", type=Path, default=Path("runs"), help="root of the run folders"
    )
    parser.add_argument(
        "--env-kwargs",
        nargs="*",
        default=None,
        metavar="KEY=VALUE",
        help="environment arguments, values parsed as YAML; they override the config's "
        "env_kwargs (default: none)",
    )
    parser.add_argument(
        "--layouts",
        type=layout_range,
        default=None,
        metavar="FIRST-LAST",
        help="train layouts the episodes replay, e.g. 200-1999 (default: drawn from the split)",
    )
    parser.add_argument(
        "--expert-data",
        type=Path,
        default=None,
        metavar="FILE",
        help="expert_rollouts.npz of an earlier run to reuse instead of collecting expert "
        "episodes (default: collect)",
    )
    parser.add_argument(
        "--obs-std-floor",
        type=float,
        default=OBS_STD_FLOOR,
        help="smallest observation std the normalisation divides by",
    )
    parser.add_argument(
        "--action-grid",
        choices=ACTION_GRIDS,
        default="none",
        help="'expert': snap the policy's action to the grid the expert's actions lie on "
        "(mast_route's target grid); 'none': a continuous action",
    )
    parser.add_argument(
        "--backend",
        choices=BACKENDS,
        default=None,
        help="where the episodes run: batched, the env id's batched backend (default where it "
        "has one), or pybullet, the single env",
    )
    parser.add_argument(
        "--num-envs",
        type=positive_int,
        default=BATCHED_ENVS,
        help="sub-envs of the batched backend: episodes run at a time",
    )
    parser.add_argument(
        "--no-progress", action="store_true", help="no progress bars (on stderr by default)"
    )
    return parser


def layout_range(text: str) -> tuple[int, int]:
    """``"FIRST-LAST"`` (inclusive, FIRST ≤ LAST, both ≥ 0) as a tuple."""
    first, sep, last = text.partition("-")
    try:
        pair = (int(first), int(last)) if sep else None
    except ValueError:
        pair = None
    if pair is None or pair[0] < 0 or pair[1] < pair[0]:
        raise argparse.ArgumentTypeError(
            f"expected FIRST-LAST with 0 <= FIRST <= LAST, got {text!r}"
        )
    return pair


def main(argv: Sequence[str] | None = None, prog: str = "ucpr imitate") -> int:
    """Run the command with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    command = shlex.join([*prog.split(), *argv])

    def body() -> int:
        if not (args.lr > 0 and np.isfinite(args.lr)):
            raise CliError(f"--lr must be a finite number > 0, got {args.lr}")
        if not (args.obs_std_floor >= 0 and np.isfinite(args.obs_std_floor)):
            raise CliError(
                f"--obs-std-floor must be a finite number >= 0, got {args.obs_std_floor}"
            )
        run = imitate(
            args.env,
            args.expert,
            args.config,
            args.episodes,
            args.dagger,
            args.dagger_episodes,
            args.epochs,
            args.seed,
            args.log_folder,
            parse_env_kwargs(args.env_kwargs),
            args.lr,
            command,
            layouts=args.layouts,
            expert_data=args.expert_data,
            obs_std_floor=args.obs_std_floor,
            action_grid=args.action_grid,
            progress=not args.no_progress,
            backend=args.backend,
            num_envs=args.num_envs,
        )
        print(f"run saved to {run}")
        return 0

    return run_guarded(body, parser.prog)


if __name__ == "__main__":
    sys.exit(main())

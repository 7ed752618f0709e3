"""The main job: plan, train, evaluate and report on UCPR-v0 in one command.

It plans the paper loop with every planner, trains an agent on UCPR-v0 from a shipped config,
evaluates it against the scripted baselines on held-out seeds and writes one report.

    ucpr demo --out runs/demo [--algo ppo] [-n N] [--episodes 20] [--vec-env native]
        [--no-progress]

(``python -m agents.demo`` in a repository checkout; ``make demo DEMO_STEPS=N`` there; the
pieces: :mod:`ucpr_gym.training.demo`.) PPO
trains on the batched backend with ``configs/agents/ppo_ucpr_demo.yaml`` (its ``n_timesteps``
is the default budget); the evaluation puts the trained agent next to the shipped
``pretrained:UCPR-v0`` agent and every scripted baseline on the PyBullet env.

``runs/demo/`` then holds ``command.txt`` (the command that ran), ``planning/`` (CSVs, plots
and the planning report of every planner), ``train/`` (the SB3 run folder; its
``command.txt`` is the ``train`` command that reproduces it), ``eval/`` (results tables and
plots) and ``report.md``.
"""

from __future__ import annotations

import argparse
import importlib
import shlex
import sys
import time
import warnings
from collections.abc import Sequence
from pathlib import Path

from ucpr_gym.cli import TRAINING_COMMANDS
from ucpr_gym.cli.command import (
    ErrorParser,
    atomic_output,
    positive_float,
    positive_int,
    run_guarded,
)
from ucpr_gym.config_io import load_yaml
from ucpr_gym.errors import UcprDeprecationWarning
from ucpr_gym.evaluation.pretrained import PREFIX, list_pretrained
from ucpr_gym.params import default_robot
from ucpr_gym.planning.paths.reference import METHODS, Reference
from ucpr_gym.planning.paths.segments import paper_path
from ucpr_gym.planning.paths.table import plan_table, write_csv
from ucpr_gym.seeds import HELD_OUT_SEED
from ucpr_gym.training.demo import (
    DEMO_ALGOS,
    DEMO_ENV,
    DEMO_EVAL_EPISODES,
    VERDICT_BASELINES,
    demo_config,
    demo_timesteps,
    mean_rms_mm,
    planning_report,
    verdict,
)
from ucpr_gym.training.sb3.factory import require_extra
from ucpr_gym.training.sb3.native_vec import NATIVE

__all__ = ["build_parser", "main", "run", "run_planning"]


def run_planning(out: Path, speed: float = 1.0, dt_s: float = 0.01) -> str:
    """Plan the paper loop with every planner into ``out``; returns the planning report."""
    out.mkdir(parents=True, exist_ok=True)
    robot, path = default_robot(), paper_path()
    from ucpr_gym.figures.plan import plot_plan  # optional: matplotlib

    unplanned = plan_table(Reference(path, "unplanned", speed), robot, dt_s)
    for method in METHODS:
        table = plan_table(Reference(path, method, speed), robot, dt_s)
        with atomic_output(out / f"plan_{method}.csv") as tmp:
            write_csv(tmp, table, "m")
        with atomic_output(out / f"plan_{method}.png") as tmp:
            plot_plan(tmp, table, None if method == "unplanned" else unplanned, method, "mm")
        print(
            f"{method:>10}: T in [{table.tensions_n.min():.2f}, {table.tensions_n.max():.2f}] N"
            f" (inverse dynamics)  -> {out}/plan_{method}.csv, .png"
        )
    report = planning_report(robot, path, speed)
    with atomic_output(out / "report.md") as tmp:
        tmp.write_text(report, encoding="utf-8")
    return report


def sibling(prog: str, command: str) -> list[str]:
    """The prefix of another command next to the demo's: ``ucpr demo`` → ``ucpr train``,
    ``python -m agents.demo`` → ``python -m agents.train``."""
    *head, last = prog.split()
    return [*head, last.replace("demo", command)]


def train_command(args: argparse.Namespace, config: Path, train_dir: Path) -> str:
    """The ``train`` command that reproduces the demo's training run."""
    argv = ["--env", DEMO_ENV, "--algo", args.algo, "--config", _shown(config)]
    argv += ["-n", str(args.n_timesteps), "--seed", str(args.seed), "-f", str(train_dir)]
    argv += ["--vec-env", args.vec_env, "--eval-freq", str(args.eval_freq)]
    argv += ["--eval-episodes", str(DEMO_EVAL_EPISODES)]
    return shlex.join([*sibling(args.prog, "train"), *argv])


def _shown(path: Path) -> str:
    """``path`` relative to the working directory when it lies inside it, else absolute."""
    path = Path(path).resolve()
    return str(path.relative_to(Path.cwd())) if path.is_relative_to(Path.cwd()) else str(path)


def run(args: argparse.Namespace) -> int:
    """The job: plan, train, evaluate (``ucpr evaluate``), write ``report.md``."""
    from ucpr_gym.training.sb3.train import train  # optional: stable_baselines3

    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    (out / "command.txt").write_text(args.command + "\n")
    print("== 1/3 planning the paper loop with every planner")
    run_planning(out / "planning", args.speed, args.dt)
    t_plan = time.perf_counter() - t0
    config = demo_config(args.algo)
    print(
        f"== 2/3 training {args.algo} on {DEMO_ENV} ({args.vec_env} backend, {_shown(config)}) "
        f"for {args.n_timesteps} steps"
    )
    run_dir = train(
        DEMO_ENV,
        args.algo,
        config=config,
        n_timesteps=args.n_timesteps,
        seed=args.seed,
        log_folder=out / "train",
        vec_env=args.vec_env,
        eval_freq=args.eval_freq,
        eval_episodes=DEMO_EVAL_EPISODES,
        progress_bar=not args.no_progress,
        command=f"# run by: {args.command}\n{train_command(args, config, out / 'train')}",
    )
    trained = load_yaml(run_dir / "config.yml")["n_timesteps_trained"]
    t_train = time.perf_counter() - t0 - t_plan
    pretrained = f"{PREFIX}{DEMO_ENV}" if DEMO_ENV in list_pretrained() else None
    shown = f", the pretrained agent {pretrained}" if pretrained else ""
    print(
        f"== 3/3 evaluating {run_dir.name}{shown} and the scripted baselines on "
        f"{args.episodes} held-out seeds"
    )
    eval_dir = out / "eval"
    eval_argv = ["--env", DEMO_ENV, "--model", str(run_dir)]
    eval_argv += ["--model", pretrained] if pretrained else []
    eval_argv += ["--baselines", "all", "--episodes", str(args.episodes), "--out", str(eval_dir)]
    eval_argv += ["--no-progress"] if args.no_progress else []
    eval_argv += ["--env-kwargs"]  # every policy on the env's defaults, as the baselines
    eval_prog = sibling(args.prog, "evaluate")
    # `ucpr evaluate`, imported as `ucpr` imports its commands: when it runs (its imports
    # would double the time of `ucpr demo --help`)
    evaluate = importlib.import_module(TRAINING_COMMANDS["evaluate"])
    code = evaluate.main(eval_argv, prog=" ".join(eval_prog))
    if code:
        return code
    table = (eval_dir / "results.md").read_text()
    rms = mean_rms_mm(eval_dir / "episodes.csv")
    learned = next(iter(rms))  # the first policy evaluated is the demo's run
    lines = [
        "# ucpr_gym demo report",
        "",
        f"Trained `{args.algo}` on `{DEMO_ENV}` for {trained} steps on the {args.vec_env} "
        f"backend (config `{_shown(config)}`, seed {args.seed}; run folder `{run_dir}`), then "
        f"evaluated it{shown} and every scripted baseline on the PyBullet env, seeds "
        f"{HELD_OUT_SEED}–{HELD_OUT_SEED + args.episodes - 1}. "
        f"Wall time {time.perf_counter() - t0:.0f} s: planning {t_plan:.0f} s, training "
        f"{t_train:.0f} s, evaluation {time.perf_counter() - t0 - t_plan - t_train:.0f} s.",
        "",
        *(verdict(rms, learned, b) for b in VERDICT_BASELINES if b in rms),
        "",
        "## Results (mean ± std over episodes)",
        "",
        table,
        "",
        "Plots: `eval/learning_curve.png`, `eval/tracking_error.png`, `eval/cables.png`, "
        "`eval/path_3d.png`. Planning tables: `planning/report.md`. Commands: `command.txt` (this "
        f"job), `{_shown(run_dir / 'command.txt')}` (the training run alone), "
        f"`{shlex.join([*eval_prog, *eval_argv])}` (the evaluation).",
        "",
    ]
    with atomic_output(out / "report.md") as tmp:
        tmp.write_text("\n".join(lines), encoding="utf-8")
    for base in VERDICT_BASELINES:
        if base in rms:
            print(verdict(rms, learned, base))
    print(f"report: {out / 'report.md'}")
    return 0


def build_parser(prog: str = "ucpr demo") -> ErrorParser:
    """The command-line options of ``ucpr demo``."""
    summary = " ".join(__doc__.split("\n\n")[:2]).replace("\n", " ")
    parser = ErrorParser(prog=prog, description=summary)
    parser.add_argument(
        "--out", type=Path, default=Path("runs/demo"), help="output folder of the whole job"
    )
    parser.add_argument("--algo", choices=DEMO_ALGOS, default="ppo", help="SB3 algorithm to train")
    budgets = ", ".join(f"{a} {demo_timesteps(a)}" for a in DEMO_ALGOS)
    parser.add_argument(
        "-n",
        "--n-timesteps",
        type=positive_int,
        default=None,
        help=f"training steps (default: {budgets}); PPO rounds up to whole rollouts",
    )
    parser.add_argument(
        "--episodes", type=positive_int, default=20, help="evaluation episodes per policy"
    )
    parser.add_argument("--seed", type=int, default=0, help="training seed")
    parser.add_argument(
        "--eval-freq",
        type=int,
        default=50_000,
        help="evaluate every N steps while training (0: off)",
    )
    parser.add_argument(
        "--speed",
        type=positive_float,
        default=1.0,
        help="speed of the planning part (the env uses its own default)",
    )
    parser.add_argument(
        "--dt", type=positive_float, default=0.01, help="sample period of the planning tables in s"
    )
    parser.add_argument(
        "--vec-env",
        choices=(NATIVE, "dummy", "subproc"),
        default=NATIVE,
        help="training envs: native = the batched backend; dummy/subproc: PyBullet envs",
    )
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress bars (training and evaluation; on stderr by default)",
    )
    parser.add_argument(
        "--progress",
        action="store_true",
        help="deprecated, does nothing: progress is shown by default (--no-progress: none)",
    )
    return parser


def main(argv: Sequence[str] | None = None, prog: str = "ucpr demo") -> int:
    """Run the command with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    args.prog, args.command = prog, shlex.join([*prog.split(), *argv])
    if args.n_timesteps is None:
        args.n_timesteps = demo_timesteps(args.algo)

    def body() -> int:
        if args.progress:
            warnings.warn(
                f"{prog} --progress is deprecated and does nothing: every command shows its "
                "progress by default (--no-progress turns it off)",
                UcprDeprecationWarning,
                stacklevel=2,
            )
        require_extra(("stable_baselines3", "torch", "matplotlib"))
        return run(args)

    return run_guarded(body, parser.prog)


if __name__ == "__main__":
    sys.exit(main())

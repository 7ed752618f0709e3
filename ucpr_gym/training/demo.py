"""The main job: plan, train, evaluate and report on UCPR-v0 in one command.

It plans the paper loop with every planner, trains an agent on UCPR-v0 from a shipped config,
evaluates it against the scripted baselines on held-out seeds and writes one report.

    ucpr demo --out runs/demo [--algo ppo] [-n 150000] [--episodes 20]

(``python -m agents.demo`` in a repository checkout; ``make demo DEMO_STEPS=N`` there.)

``runs/demo/`` then holds ``planning/`` (CSVs, plots and the planning report of every planner),
``train/`` (the SB3 run folder), ``eval/`` (results tables and plots) and ``report.md``.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import yaml

from ucpr_gym.cli.command import (
    ErrorParser,
    atomic_output,
    positive_float,
    positive_int,
    run_guarded,
)
from ucpr_gym.model.kinematics import make_q
from ucpr_gym.model.workspace import static_tensions
from ucpr_gym.params import RobotParams, default_robot
from ucpr_gym.planning.deviation import path_deviation_m
from ucpr_gym.planning.paths import ArcSegment, PiecewisePath, paper_path
from ucpr_gym.planning.peaks import segment_peaks
from ucpr_gym.planning.reference import METHODS, Reference
from ucpr_gym.planning.table import plan_table, write_csv
from ucpr_gym.training.factory import require_extra

__all__ = ["main", "planning_report", "run_planning"]

DEMO_ENV = "UCPR-v0"
DEMO_TIMESTEPS = {"ppo": 150_000, "sac": 60_000, "td3": 60_000, "tqc": 60_000}


def planning_report(robot: RobotParams, path: PiecewisePath, speed: float = 1.0) -> str:
    """Markdown tables: per-segment peaks of each planner, arc deviation, static tensions."""
    lines = [f"# Planning report: path '{path.name}', speed {speed:g}", ""]
    lines += [
        "## Peak velocity and acceleration of every planned segment",
        "",
        "| planner | axis | segment [s] | Δp [mm] | max abs v [mm/s] (at s) "
        "| max abs a [mm/s²] (at s) |",
        "|---|---|---|---|---|---|",
    ]
    planned = [m for m in METHODS if m != "unplanned"]
    for method in planned:
        for s in segment_peaks(Reference(path, method, speed)):
            lines.append(
                f"| {method} | {s.axis} | {s.t0_s:g}–{s.t1_s:g} | {1e3 * s.delta_m:+.1f} "
                f"| {1e3 * s.v_peak_m_s:.3f} ({s.t_v_peak_s:.2f}) "
                f"| {1e3 * s.a_peak_m_s2:.3f} ({s.t_a_peak_s:.2f}) |"
            )
    arcs = tuple(k for k, seg in enumerate(path.segments) if isinstance(seg, ArcSegment))
    if arcs:
        lines += [
            "",
            f"## Deviation from the given arc(s) (segments {list(arcs)})",
            "",
            "| planner | max distance to the arc [mm] | max time-matched error [mm] |",
            "|---|---|---|",
        ]
        for method in planned:
            geo, timed = path_deviation_m(Reference(path, method, speed), arcs)
            lines.append(f"| {method} | {1e3 * geo:.3f} | {1e3 * timed:.3f} |")
    verts = path.vertices_m[:-1] if path.closed else path.vertices_m
    tens = static_tensions(robot, make_q(verts))
    lines += [
        "",
        "## Static tensions at the vertices (masts nominal)",
        "",
        "| vertex | x, y, z [mm] | T1 [N] | T2 [N] | T3 [N] |",
        "|---|---|---|---|---|",
    ]
    for k, (v, t) in enumerate(zip(verts, tens, strict=True)):
        lines.append(
            f"| P{k} | {', '.join(f'{1e3 * c:.0f}' for c in v)} "
            f"| {t[0]:.3f} | {t[1]:.3f} | {t[2]:.3f} |"
        )
    return "\n".join(lines) + "\n"


def run_planning(out: Path, speed: float = 1.0, dt_s: float = 0.01) -> str:
    """Plan the paper loop with every planner into ``out``; returns the planning report."""
    out.mkdir(parents=True, exist_ok=True)
    robot, path = default_robot(), paper_path()
    from ucpr_gym.figures.plan import plot_plan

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


def run(args: argparse.Namespace) -> int:
    from ucpr_gym.training import evaluate as ev
    from ucpr_gym.training.train import train

    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    print("== 1/3 planning the paper loop with every planner")
    run_planning(out / "planning", args.speed, args.dt)
    print(f"== 2/3 training {args.algo} on {DEMO_ENV} for {args.n_timesteps} steps")
    run_dir = train(
        DEMO_ENV,
        args.algo,
        n_timesteps=args.n_timesteps,
        seed=args.seed,
        log_folder=out / "train",
        vec_env="subproc",
        eval_freq=args.eval_freq,
        eval_episodes=3,
        progress_bar=args.progress,
        command=args.command,
    )
    trained = yaml.safe_load((run_dir / "config.yml").read_text())["n_timesteps_trained"]
    t_train = time.perf_counter() - t0
    print(
        f"== 3/3 evaluating {run_dir.name} and the scripted baselines on "
        f"{args.episodes} held-out seeds"
    )
    eval_dir = out / "eval"
    code = ev.main(
        [
            "--env",
            DEMO_ENV,
            "--model",
            str(run_dir),
            "--episodes",
            str(args.episodes),
            "--out",
            str(eval_dir),
        ]
    )
    if code:
        return code
    table = (eval_dir / "results.md").read_text()
    report = [
        "# ucpr_gym demo report",
        "",
        f"Trained `{args.algo}` on `{DEMO_ENV}` for {trained} steps (seed {args.seed}; "
        f"run folder `{run_dir}`), then evaluated it with every scripted baseline on seeds "
        f"{ev.DEFAULT_EVAL_SEED}–{ev.DEFAULT_EVAL_SEED + args.episodes - 1}. "
        f"Wall time {time.perf_counter() - t0:.0f} s (training {t_train:.0f} s).",
        "",
        "## Results (mean ± std over episodes)",
        "",
        table,
        "",
        "Plots: `eval/learning_curve.png`, `eval/tracking_error.png`, `eval/cables.png`, "
        "`eval/path_3d.png`. Planning tables: `planning/report.md`.",
        "",
    ]
    with atomic_output(out / "report.md") as tmp:
        tmp.write_text("\n".join(report), encoding="utf-8")
    print(f"report: {out / 'report.md'}")
    return 0


def build_parser(prog: str = "ucpr demo") -> ErrorParser:
    """The command-line options of ``ucpr demo``."""
    summary = " ".join(__doc__.split("\n\n")[:2]).replace("\n", " ")
    parser = ErrorParser(prog=prog, description=summary)
    parser.add_argument(
        "--out", type=Path, default=Path("runs/demo"), help="output folder of the whole job"
    )
    parser.add_argument(
        "--algo", choices=sorted(DEMO_TIMESTEPS), default="ppo", help="SB3 algorithm to train"
    )
    budgets = ", ".join(f"{a} {n}" for a, n in DEMO_TIMESTEPS.items())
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
        default=10_000,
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
    parser.add_argument("--progress", action="store_true", help="show SB3's progress bar")
    return parser


def main(argv: Sequence[str] | None = None, prog: str = "ucpr demo") -> int:
    """Run the command with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    args.command = shlex.join([*prog.split(), *argv])
    if args.n_timesteps is None:
        args.n_timesteps = DEMO_TIMESTEPS[args.algo]

    def body() -> int:
        require_extra(("stable_baselines3", "torch", "matplotlib"))
        return run(args)

    return run_guarded(body, parser.prog)


if __name__ == "__main__":
    sys.exit(main())

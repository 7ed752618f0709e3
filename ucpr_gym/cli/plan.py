"""``ucpr plan``: sample a planned reference of the end-effector and write CSV (and a plot)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ucpr_gym.cli.common import add_force_arg, add_reference_args, atomic_output
from ucpr_gym.params import load_robot
from ucpr_gym.planning.paths import load_path, paper_path
from ucpr_gym.planning.reference import Reference
from ucpr_gym.planning.table import PLAN_COLUMNS, plan_table, write_csv

__all__ = ["add_parser", "run"]


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "plan",
        help="plan the end-effector trajectory and write a CSV",
        description="Plan the path with a per-axis profile and write the columns "
        f"{','.join(PLAN_COLUMNS)} (tensions in N from inverse dynamics, masts nominal).",
    )
    add_reference_args(p)
    p.add_argument("--out", type=Path, required=True, help="output CSV file ('-' for stdout)")
    add_force_arg(p)
    p.add_argument(
        "--plot",
        type=Path,
        default=None,
        help="also write a PNG: planned vs unplanned p, v, a, cable lengths, tensions",
    )


def run(args: argparse.Namespace) -> int:
    robot = load_robot(args.robot)
    path = paper_path() if args.path is None else load_path(args.path)
    reference = Reference(path, args.method, args.speed)
    table = plan_table(reference, robot, args.dt)
    unplanned = None
    if args.plot is not None:
        unplanned = plan_table(Reference(path, "unplanned", args.speed), robot, args.dt)
    with atomic_output(args.out, args.force) as csv_tmp:
        if args.plot is not None:
            from ucpr_gym.plots import plot_plan

            with atomic_output(args.plot, args.force) as png_tmp:
                write_csv(csv_tmp, table, args.units)
                plot_plan(png_tmp, table, unplanned, args.method, args.units)
        else:
            write_csv(csv_tmp, table, args.units)
    print(
        f"wrote {args.out} ({len(table.t_s)} samples, {reference.duration_s:g} s)"
        + (f" and {args.plot}" if args.plot else "")
    )
    return 0

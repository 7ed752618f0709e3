"""``ucpr plan``: sample a planned reference of the end-effector and write CSV (and a plot).

Before anything is written the plan is checked on an internal 1 kHz grid (independent of
``--dt``): its distance from the given path against ``--max-deviation-m``, and every actuator
(cable tensions, winch drum speed and acceleration) against the robot's limits. A failed check
is one line on stderr and exit 2, with no output file. The figures of the checks go to stdout
and to a JSON sidecar ``<out stem>.meta.json`` next to the CSV.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ucpr_gym.cli.common import add_reference_args, atomic_output, positive_float
from ucpr_gym.params import load_robot
from ucpr_gym.planning.deviation import PathDeviation, check_deviation
from ucpr_gym.planning.feasibility import PlanFeasibility, check_feasibility
from ucpr_gym.planning.paths import load_path, paper_path
from ucpr_gym.planning.reference import Reference
from ucpr_gym.planning.table import PLAN_COLUMNS, plan_table, write_csv

__all__ = ["DEFAULT_MAX_DEVIATION_M", "add_parser", "meta_path", "run"]

# The paper's own planners leave its 0.1 m arcs by up to 11.8 mm (double-S; quintic 6.5 mm,
# cycloid 4.8 mm): the default passes them and stops a path planned into something else.
DEFAULT_MAX_DEVIATION_M = 0.015


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "plan",
        help="plan the end-effector trajectory and write a CSV",
        description="Plan the path with a per-axis profile and write the columns "
        f"{','.join(PLAN_COLUMNS)} (tensions in N from inverse dynamics, masts nominal). The "
        "plan is first checked at 1 kHz against the given path (--max-deviation-m) and the "
        "robot's cable-tension and winch limits; a violation exits 2 naming the worst one and "
        "the speed factor that would fix it.",
    )
    add_reference_args(p)
    p.add_argument("--out", type=Path, required=True, help="output CSV file")
    p.add_argument(
        "--plot",
        type=Path,
        default=None,
        help="also write a PNG: planned vs unplanned p, v, a, cable lengths, tensions",
    )
    p.add_argument(
        "--max-deviation-m",
        type=positive_float,
        default=DEFAULT_MAX_DEVIATION_M,
        help="largest allowed distance of the planned path from the given one, in m "
        f"(default {DEFAULT_MAX_DEVIATION_M:g})",
    )


def meta_path(out: Path) -> Path:
    """The JSON sidecar written next to the CSV ``out``."""
    return out.with_name(out.stem + ".meta.json")


def _meta(args, reference: Reference, dev: PathDeviation, feas: PlanFeasibility) -> dict:
    return {
        "method": reference.method,
        "speed": reference.speed,
        "duration_s": reference.duration_s,
        "units": args.units,
        "dt_s": args.dt,
        "max_deviation_m": dev.max_m,
        "max_deviation_time_s": dev.time_s,
        "max_deviation_segment": dev.segment,
        "max_deviation_limit_m": args.max_deviation_m,
        "speed_factor": feas.speed_factor,
        "checks": [
            {
                "quantity": c.quantity,
                "time_s": c.time_s,
                "segment": c.segment,
                "actuator": c.actuator,
                "value": c.value,
                "limit": c.limit,
                "unit": c.unit,
                "speed_factor": c.speed_factor,
            }
            for c in feas.checks
        ],
        "check_samples": feas.n_samples,
    }


def run(args: argparse.Namespace) -> int:
    robot = load_robot(args.robot)
    path = paper_path() if args.path is None else load_path(args.path)
    reference = Reference(path, args.method, args.speed)
    dev = check_deviation(reference, args.max_deviation_m)
    feas = check_feasibility(reference, robot)
    table = plan_table(reference, robot, args.dt)
    unplanned = None
    if args.plot is not None:
        unplanned = plan_table(Reference(path, "unplanned", args.speed), robot, args.dt)
    meta = _meta(args, reference, dev, feas)
    with atomic_output(args.out) as csv_tmp, atomic_output(meta_path(args.out)) as meta_tmp:
        write_csv(csv_tmp, table, args.units)
        meta_tmp.write_text(json.dumps(meta, indent=1) + "\n", encoding="utf-8")
        if args.plot is not None:
            from ucpr_gym.plots import plot_plan

            with atomic_output(args.plot) as png_tmp:
                plot_plan(png_tmp, table, unplanned, args.method, args.units)
    w = feas.worst
    print(
        f"wrote {args.out} ({len(table.t_s)} samples, {reference.duration_s:g} s)"
        + (f" and {args.plot}" if args.plot else "")
        + f"; max deviation from the given path {1e3 * dev.max_m:.3f} mm at t={dev.time_s:.3f} s "
        f"(segment {dev.segment}); most limiting: {w.quantity} ({w.who} at t={w.time_s:.3f} s)"
        f", every limit holds up to speed factor {feas.speed_factor:.4g} "
        f"(--speed {reference.speed * feas.speed_factor:.4g})"
    )
    return 0

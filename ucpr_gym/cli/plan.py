"""``ucpr plan``: sample a planned reference of the end-effector and write CSV (and a plot).

``--method topp`` times the given path itself as fast as the robot allows
(:func:`ucpr_gym.planning.timing.topp.time_optimal`); ``--speed`` is then a fraction of that speed.

Before anything is written the plan is checked on an internal 1 kHz grid (independent of
``--dt``): its distance from the given path against ``--max-deviation-m``, and every actuator
(cable tensions, winch drum speed and acceleration) against the robot's limits. A failed check
is one line on stderr and exit 2, with no output file. The figures of the checks go to stdout
and to a JSON sidecar ``<out stem>.meta.json`` next to the CSV.
"""

from __future__ import annotations

import argparse
import contextlib
import json
from pathlib import Path

from ucpr_gym.checks import check_sample_count
from ucpr_gym.cli.command import (
    CliError,
    add_force_arg,
    add_reference_args,
    atomic_output,
    positive_float,
)
from ucpr_gym.cli.outputs import writes_in_place
from ucpr_gym.config_io import load_yaml
from ucpr_gym.masts.scenarios import obstacles_from_config
from ucpr_gym.masts.setpoints import load_masts, masts_for_obstacles
from ucpr_gym.params import load_robot
from ucpr_gym.planning.paths.deviation import PathDeviation, check_deviation
from ucpr_gym.planning.paths.reference import METHODS, Reference
from ucpr_gym.planning.paths.segments import load_path, paper_path
from ucpr_gym.planning.paths.table import MAST_COLUMNS, PLAN_COLUMNS, plan_table, write_csv
from ucpr_gym.planning.timing.feasibility import (
    PlanFeasibility,
    check_feasibility,
    max_tension_rate,
)
from ucpr_gym.planning.timing.topp_constraints import ToppLimits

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
    add_reference_args(
        p,
        (*METHODS, "topp"),
        method_help="planner applied per axis between knots, the given path itself, or topp: "
        "the time-optimal timing of the given path under the tension and winch limits",
        speed_help="time-scale factor: 2 runs the loop in half the time; with topp, the "
        "fraction of the time-optimal speed (default 1)",
    )
    p.add_argument("--out", type=Path, required=True, help="output CSV file ('-' for stdout)")
    add_force_arg(p)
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
    p.add_argument(
        "--masts",
        type=Path,
        default=None,
        help="mast set-point YAML (targets over the path's own time; see "
        "ucpr_gym.masts.setpoints): plan with the masts moving, check the mast rates, "
        f"and add the columns {','.join(MAST_COLUMNS)}",
    )
    p.add_argument(
        "--obstacles",
        type=Path,
        default=None,
        help="obstacle YAML ({obstacles: [{type: sphere|box|cylinder, center_m: ..., ...}]}): "
        "the mast planner chooses the mast set-points along the plan (as --masts, with the "
        "smallest cable clearance reported)",
    )
    topp = p.add_argument_group("topp (time-optimal timing; needs the 'topp' extra: toppra)")
    topp.add_argument(
        "--tension-margin-n",
        type=positive_float,
        default=0.5,
        help="keep tensions >= T_min + this margin, in N (default 0.5)",
    )
    topp.add_argument(
        "--ee-speed-max", type=positive_float, default=None, help="end-effector speed limit, m/s"
    )
    topp.add_argument(
        "--ee-accel-max",
        type=positive_float,
        default=None,
        help="per-axis end-effector acceleration limit, m/s²",
    )
    topp.add_argument(
        "--smooth-s",
        type=positive_float,
        default=None,
        help="filter ṡ(t) over this window (s) for a bounded tension rate, then slow down "
        "uniformly until every limit holds again (default: the bang-bang optimum)",
    )
    topp.add_argument(
        "--grid",
        type=int,
        default=2000,
        help="number of grid intervals along the path (default 2000)",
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


def _topp(args, path, robot):
    try:
        from ucpr_gym.planning.timing.topp import time_optimal  # optional: toppra
    except ImportError:
        raise CliError("--method topp needs toppra: pip install 'ucpr_gym[topp]'") from None
    if args.grid < 10:
        raise CliError(f"--grid must be an integer >= 10, got {args.grid}")
    limits = ToppLimits(args.tension_margin_n, args.ee_speed_max, args.ee_accel_max)
    plan = time_optimal(path, robot, limits, n_grid=args.grid)
    optimal_s = plan.optimal_duration_s
    if args.smooth_s is not None:
        from ucpr_gym.planning.timing.topp_smooth import smooth  # optional: toppra

        plan = smooth(plan, args.smooth_s)
    return plan.at_speed(args.speed), optimal_s


def _topp_meta(plan, optimal_s: float, smooth_s: float | None) -> dict:
    runs = plan.active_constraints()
    share: dict[str, float] = {}
    for t0, t1, name in runs:
        share[name] = share.get(name, 0.0) + (t1 - t0)
    return {
        "optimal_duration_s": optimal_s,
        "smooth_s": smooth_s,
        "smoothed_duration_s": plan.optimal_duration_s if smooth_s else None,
        "tension_margin_n": plan.limits.tension_margin_n,
        "active_time_s": share,
        "active_runs": [{"t0_s": a, "t1_s": b, "constraint": n} for a, b, n in runs],
    }


def _obstacle_masts(args, reference, robot):
    data = load_yaml(args.obstacles)
    if not isinstance(data, dict) or set(data) != {"obstacles"} or not data["obstacles"]:
        raise CliError(f"{args.obstacles}: expected a mapping with a non-empty list 'obstacles'")
    try:
        obstacles = obstacles_from_config(data["obstacles"])
    except ValueError as exc:
        raise CliError(f"{args.obstacles}: {exc}") from None
    masts, clearance, when = masts_for_obstacles(reference, robot, obstacles)
    if clearance <= 0.0:
        raise CliError(
            f"the mast planner could not keep the cables clear of the obstacles in "
            f"{args.obstacles}: a cable touches one at t={when:.3f} s"
        )
    return masts, clearance


def _masts(args, path, robot):
    if args.masts is None:
        return None
    schedule = load_masts(args.masts, robot)
    if schedule.times_s[-1] > path.duration_s + 1e-9:
        raise CliError(
            f"{args.masts}: the last waypoint t_s={schedule.times_s[-1]:g} s is after the end "
            f"of the path ({path.duration_s:g} s)"
        )
    return schedule.scaled(args.speed)


def run(args: argparse.Namespace) -> int:
    for flag in ("masts", "obstacles"):
        if getattr(args, flag) is not None and args.method == "topp":
            raise CliError(f"--{flag} works with the per-axis methods, not with --method topp")
    if args.masts is not None and args.obstacles is not None:
        raise CliError("give either --masts or --obstacles, not both")
    robot = load_robot(args.robot)
    path = paper_path() if args.path is None else load_path(args.path)
    if args.method == "topp":
        reference, optimal_s = _topp(args, path, robot)
    else:
        reference = Reference(path, args.method, args.speed)
    check_sample_count(reference.duration_s, args.dt)  # the output grid fits, before any work
    masts, clearance = _masts(args, path, robot), None
    if args.obstacles is not None:
        masts, clearance = _obstacle_masts(args, reference, robot)
    dev = check_deviation(reference, args.max_deviation_m)
    feas = check_feasibility(reference, robot, masts=masts)
    table = plan_table(reference, robot, args.dt, masts)
    unplanned = None
    if args.plot is not None:  # the given path run in the same time as the plan
        same = args.speed * path.duration_s / reference.duration_s if args.method == "topp" else 1
        unplanned = plan_table(Reference(path, "unplanned", args.speed * same), robot, args.dt)
    meta = _meta(args, reference, dev, feas)
    rate, rate_t = max_tension_rate(reference, robot, masts=masts)
    meta["max_tension_rate_n_s"], meta["max_tension_rate_time_s"] = rate, rate_t
    if args.method == "topp":
        meta["topp"] = _topp_meta(reference, optimal_s, args.smooth_s)
    if clearance is not None:
        meta["min_cable_clearance_m"] = clearance
    # A stream or device (stdout, /dev/null, a FIFO) has no directory for a sidecar.
    sidecar = None if writes_in_place(args.out) else meta_path(args.out)
    with contextlib.ExitStack() as stack:
        csv_tmp = stack.enter_context(atomic_output(args.out, args.force))
        meta_tmp = (
            None if sidecar is None else stack.enter_context(atomic_output(sidecar, args.force))
        )
        write_csv(csv_tmp, table, args.units)
        if meta_tmp is not None:
            meta_tmp.write_text(json.dumps(meta, indent=1) + "\n", encoding="utf-8")
        if args.plot is not None:
            from ucpr_gym.figures.plan import plot_plan  # optional: matplotlib

            png_tmp = stack.enter_context(atomic_output(args.plot, args.force))
            topp = reference if args.method == "topp" else None
            plot_plan(png_tmp, table, unplanned, args.method, args.units, topp)
    w = feas.worst
    print(
        f"wrote {args.out} ({len(table.t_s)} samples, {reference.duration_s:g} s)"
        + (f" and {args.plot}" if args.plot else "")
        + f"; max deviation from the given path {1e3 * dev.max_m:.3f} mm at t={dev.time_s:.3f} s "
        f"(segment {dev.segment}); most limiting: {w.quantity} ({w.who} at t={w.time_s:.3f} s)"
        f", every limit holds up to speed factor {feas.speed_factor:.5g} "
        f"(--speed {reference.speed * feas.speed_factor:.5g}); max |dT/dt| {rate:.4g} N/s at "
        f"t={rate_t:.3f} s (1 kHz differences)"
    )
    if clearance is not None:
        print(f"mast planner: smallest cable-obstacle clearance {1e3 * clearance:.1f} mm")
    if args.method == "topp":
        shares = ", ".join(
            f"{name} {t:.3f} s" for name, t in sorted(meta["topp"]["active_time_s"].items())
        )
        smoothed = (
            f"; smoothed over {args.smooth_s:g} s: {reference.optimal_duration_s:.4f} s "
            f"(+{100 * (reference.optimal_duration_s / optimal_s - 1):.1f} %)"
            if args.smooth_s
            else ""
        )
        print(f"time-optimal duration {optimal_s:.4f} s{smoothed}; active: {shares}")
    return 0

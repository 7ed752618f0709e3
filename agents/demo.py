"""The main job (``make demo``): plan the paper loop with every planner, write CSVs, plots and
a Markdown report of the figures the paper discusses.

    python -m agents.demo --out runs/demo [--speed 1] [--dt 0.01]
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from ucpr_gym.cli.common import ErrorParser, atomic_output, positive_float, run_guarded
from ucpr_gym.model.kinematics import make_q
from ucpr_gym.model.workspace import static_tensions
from ucpr_gym.params import RobotParams, default_robot
from ucpr_gym.planning.paths import ArcSegment, paper_path
from ucpr_gym.planning.paths import Path as UcprPath
from ucpr_gym.planning.reference import METHODS, Reference
from ucpr_gym.planning.report import path_deviation_m, segment_peaks
from ucpr_gym.planning.table import plan_table, write_csv

__all__ = ["main", "planning_report"]


def planning_report(robot: RobotParams, path: UcprPath, speed: float = 1.0) -> str:
    """Markdown tables: per-segment peaks of each planner, arc deviation, static tensions."""
    lines = [f"# Planning report: path '{path.name}', speed {speed:g}", ""]
    lines += ["## Peak velocity and acceleration of every planned segment", "",
              "| planner | axis | segment [s] | Δp [mm] | max abs v [mm/s] (at s) "
              "| max abs a [mm/s²] (at s) |",
              "|---|---|---|---|---|---|"]
    planned = [m for m in METHODS if m != "unplanned"]
    for method in planned:
        for s in segment_peaks(Reference(path, method, speed)):
            lines.append(
                f"| {method} | {s.axis} | {s.t0_s:g}–{s.t1_s:g} | {1e3 * s.delta_m:+.1f} "
                f"| {1e3 * s.v_peak_m_s:.3f} ({s.t_v_peak_s:.2f}) "
                f"| {1e3 * s.a_peak_m_s2:.3f} ({s.t_a_peak_s:.2f}) |")
    arcs = tuple(k for k, seg in enumerate(path.segments) if isinstance(seg, ArcSegment))
    if arcs:
        lines += ["", f"## Deviation from the given arc(s) (segments {list(arcs)})", "",
                  "| planner | max distance to the arc [mm] | max time-matched error [mm] |",
                  "|---|---|---|"]
        for method in planned:
            geo, timed = path_deviation_m(Reference(path, method, speed), arcs)
            lines.append(f"| {method} | {1e3 * geo:.3f} | {1e3 * timed:.3f} |")
    verts = path.vertices_m[:-1] if path.closed else path.vertices_m
    tens = static_tensions(robot, make_q(verts))
    lines += ["", "## Static tensions at the vertices (masts nominal)", "",
              "| vertex | x, y, z [mm] | T1 [N] | T2 [N] | T3 [N] |", "|---|---|---|---|---|"]
    for k, (v, t) in enumerate(zip(verts, tens, strict=True)):
        lines.append(f"| P{k} | {', '.join(f'{1e3 * c:.0f}' for c in v)} "
                     f"| {t[0]:.3f} | {t[1]:.3f} | {t[2]:.3f} |")
    return "\n".join(lines) + "\n"


def run(out: Path, speed: float, dt_s: float) -> int:
    out.mkdir(parents=True, exist_ok=True)
    robot, path = default_robot(), paper_path()
    from ucpr_gym.plots import plot_plan

    unplanned = plan_table(Reference(path, "unplanned", speed), robot, dt_s)
    for method in METHODS:
        table = plan_table(Reference(path, method, speed), robot, dt_s)
        with atomic_output(out / f"plan_{method}.csv") as tmp:
            write_csv(tmp, table, "m")
        with atomic_output(out / f"plan_{method}.png") as tmp:
            plot_plan(tmp, table, None if method == "unplanned" else unplanned, method, "mm")
        print(f"{method:>10}: T in [{table.tensions_n.min():.2f}, {table.tensions_n.max():.2f}] N"
              f" (inverse dynamics)  -> {out}/plan_{method}.csv, .png")
    report = planning_report(robot, path, speed)
    with atomic_output(out / "report.md") as tmp:
        tmp.write_text(report, encoding="utf-8")
    print(f"report: {out / 'report.md'}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    parser = ErrorParser(prog="python -m agents.demo", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("runs/demo"))
    parser.add_argument("--speed", type=positive_float, default=1.0)
    parser.add_argument("--dt", type=positive_float, default=0.01)
    args = parser.parse_args(argv)
    return run_guarded(lambda: run(args.out, args.speed, args.dt), parser.prog)


if __name__ == "__main__":
    sys.exit(main())

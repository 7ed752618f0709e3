"""``ucpr simulate``: run a planned loop through the PyBullet simulator with the feedforward
executor and write a CSV (and optionally a plot and an mp4)."""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ucpr_gym.checks import check_sample_count
from ucpr_gym.cli.command import (
    CliError,
    ErrorParser,
    add_force_arg,
    add_reference_args,
    atomic_output,
    run_guarded,
)
from ucpr_gym.control.feedforward import FeedforwardExecutor
from ucpr_gym.csv_stream import write_csv_chunks
from ucpr_gym.figures.simulation import plot_simulation
from ucpr_gym.params import load_robot
from ucpr_gym.planning.paths.reference import Reference
from ucpr_gym.planning.paths.segments import load_path, paper_path
from ucpr_gym.planning.timing.feasibility import PlanInfeasibleError, check_feasibility
from ucpr_gym.settings import SimParams
from ucpr_gym.sim import UcprSim
from ucpr_gym.sim.run import run_feedforward

__all__ = ["SIM_COLUMNS", "add_parser", "check_dt", "main", "run"]

SIM_COLUMNS = (
    "t",
    "x",
    "y",
    "z",
    "x_ref",
    "y_ref",
    "z_ref",
    "l1",
    "l2",
    "l3",
    "T1",
    "T2",
    "T3",
    "Tm1",
    "Tm2",
    "Tm3",
)
VIDEO_FPS = 25


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "simulate",
        help="simulate the planned loop in PyBullet and write a CSV",
        description="Run the planned loop through the PyBullet simulator with the feedforward "
        "executor (pre-stretch and winch-lag compensation, masts nominal) and write the columns "
        f"{','.join(SIM_COLUMNS)}: true end-effector position, reference, actual cable "
        "lengths, simulated tensions (N, no sensor noise) and inverse-dynamics tensions Tm (N).",
    )
    add_reference_args(p)
    p.add_argument("--out", type=Path, required=True, help="output CSV file ('-' for stdout)")
    add_force_arg(p)
    p.add_argument(
        "--plot",
        type=Path,
        default=None,
        help="also write a PNG: simulated vs planned vs unplanned cable lengths and "
        "tensions, and the 3-D path vs the reference",
    )
    p.add_argument(
        "--video",
        type=Path,
        default=None,
        help=f"also write an mp4 ({VIDEO_FPS} fps of simulated time; needs imageio "
        "and imageio-ffmpeg)",
    )


def _simulate(robot, reference: Reference, dt_s: float, frame_dt_s: float | None = None):
    mode = "rgb_array" if frame_dt_s is not None else None
    with UcprSim(robot, render_mode=mode) as sim:
        try:
            sim.params.substeps(dt_s)
        except ValueError:
            raise CliError(
                f"--dt {dt_s:g} must be a multiple of the physics step "
                f"{sim.params.physics_dt_s:g} s"
            ) from None
        if mode is not None:
            pts = reference.sample(np.linspace(0.0, reference.duration_s, 400))[0]
            sim.set_reference_path(pts)
        return run_feedforward(sim, FeedforwardExecutor(robot, reference), dt_s, frame_dt_s)


def _write_csv(path: Path, trace, units: str) -> None:
    k = 1000.0 if units == "mm" else 1.0

    def rows(s: slice) -> np.ndarray:
        return np.column_stack(
            [
                trace.t_s[s],
                trace.p_m[s] * k,
                trace.p_ref_m[s] * k,
                trace.cable_length_m[s] * k,
                trace.tension_n[s],
                trace.tension_model_n[s],
            ]
        )

    write_csv_chunks(path, SIM_COLUMNS, len(trace.t_s), rows)


def check_dt(dt_s: float, duration_s: float) -> None:
    """``--dt`` must be a multiple of the physics step and at most the plan's duration.

    Checked before the simulator starts or any output is opened; the sample count is bounded
    like every sample grid (:func:`ucpr_gym.checks.check_sample_count`).
    """
    physics_dt_s = SimParams().physics_dt_s
    if dt_s < physics_dt_s * (1 - 1e-9):
        raise CliError(
            f"--dt {dt_s:g} is smaller than the physics step {physics_dt_s:g} s; "
            f"use a multiple of {physics_dt_s:g} s"
        )
    try:
        SimParams().substeps(dt_s)
    except ValueError:
        raise CliError(
            f"--dt {dt_s:g} must be a multiple of the physics step {physics_dt_s:g} s"
        ) from None
    if dt_s > duration_s:
        raise CliError(
            f"--dt {dt_s:g} is longer than the plan ({duration_s:g} s at this --speed): "
            f"it would record only the start; use --dt <= {duration_s:g}"
        )
    check_sample_count(duration_s, dt_s)


def _write_video(path: Path, frames: Sequence[np.ndarray]) -> None:
    try:
        import imageio.v2 as imageio  # optional: imageio
    except ImportError:
        raise CliError(
            "--video needs imageio and imageio-ffmpeg (pip install imageio imageio-ffmpeg)"
        ) from None
    try:
        with imageio.get_writer(
            path,
            format="FFMPEG",
            fps=VIDEO_FPS,
            codec="libx264",
            macro_block_size=1,
            ffmpeg_log_level="error",
        ) as writer:
            for frame in frames:
                writer.append_data(frame)
    except (ImportError, RuntimeError) as exc:
        raise CliError(f"cannot write the video: {str(exc).splitlines()[0]}") from None


def run(args: argparse.Namespace) -> int:
    robot = load_robot(args.robot)
    path = paper_path() if args.path is None else load_path(args.path)
    reference = Reference(path, args.method, args.speed)
    unplanned_ref = Reference(path, "unplanned", args.speed)
    check_dt(args.dt, reference.duration_s)
    if args.method != "unplanned":  # the given path's velocity jumps are the point of it
        try:  # the same check as ``ucpr plan``: simulate anyway, but say what will go wrong
            check_feasibility(reference, robot)
        except PlanInfeasibleError as exc:
            line = str(exc).splitlines()[0]
            if "tension" in exc.quantity:  # no feedforward exists: a cable would have to push
                raise CliError(line) from None
            print(f"ucpr simulate: warning: {line}", file=sys.stderr)
    if args.video is not None and importlib.util.find_spec("imageio_ffmpeg") is None:
        raise CliError(  # checked before the long run
            "--video needs imageio and imageio-ffmpeg (pip install imageio imageio-ffmpeg)"
        )
    with contextlib.ExitStack() as stack:
        csv_tmp = stack.enter_context(atomic_output(args.out, args.force))
        png_tmp = (
            None if args.plot is None else stack.enter_context(atomic_output(args.plot, args.force))
        )
        mp4_tmp = (
            None
            if args.video is None
            else stack.enter_context(atomic_output(args.video, args.force))
        )
        frame_dt = None
        if args.video is not None:
            frame_dt = max(1, round(1.0 / VIDEO_FPS / args.dt)) * args.dt
        trace = _simulate(robot, reference, args.dt, frame_dt)
        _write_csv(csv_tmp, trace, args.units)
        if png_tmp is not None:
            other = (
                trace if args.method == "unplanned" else _simulate(robot, unplanned_ref, args.dt)
            )
            plot_simulation(
                png_tmp, trace, other, robot, reference, unplanned_ref, args.method, args.units
            )
        if mp4_tmp is not None:
            _write_video(mp4_tmp, trace.frames)
    err = np.linalg.norm(trace.p_m - trace.p_ref_m, axis=1).max()
    extra = "".join(f" and {p}" for p in (args.plot, args.video) if p is not None)
    print(
        f"wrote {args.out} ({len(trace.t_s)} samples, {reference.duration_s:g} s; max "
        f"tracking error {err * 1e3:.3f} mm){extra}"
    )
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``ucpr simulate`` on its own (the ``ucpr`` entry point registers it as well)."""
    parser = ErrorParser(prog="ucpr")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=ErrorParser)
    add_parser(sub)
    args = parser.parse_args(["simulate", *(sys.argv[1:] if argv is None else argv)])
    return run_guarded(lambda: run(args), "ucpr simulate")


if __name__ == "__main__":
    sys.exit(main())

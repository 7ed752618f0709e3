"""The pieces of ``ucpr demo`` (:mod:`ucpr_gym.cli.demo`, the job itself: plan, train,
evaluate and report on UCPR-v0 in one command): its configs and budgets, the planning report
and the verdicts of the final report."""

from __future__ import annotations

import csv
from pathlib import Path

from ucpr_gym.config_io import CONFIG_DIR, load_yaml
from ucpr_gym.model.kinematics import make_q
from ucpr_gym.model.workspace import static_tensions
from ucpr_gym.params import RobotParams
from ucpr_gym.planning.paths.deviation import path_deviation_m
from ucpr_gym.planning.paths.peaks import segment_peaks
from ucpr_gym.planning.paths.reference import METHODS, Reference
from ucpr_gym.planning.paths.segments import ArcSegment, PiecewisePath
from ucpr_gym.training.sb3.factory import default_config_path

__all__ = [
    "DEMO_ALGOS",
    "DEMO_CONFIGS",
    "DEMO_ENV",
    "demo_config",
    "demo_timesteps",
    "mean_rms_mm",
    "planning_report",
    "verdict",
]

DEMO_ENV = "UCPR-v0"
#: The demo's own config per algorithm (its n_timesteps is the demo's budget); the others use
#: the shipped configs/agents/<algo>_ucpr.yaml for DEMO_TIMESTEPS steps.
DEMO_CONFIGS = {"ppo": CONFIG_DIR / "agents" / "ppo_ucpr_demo.yaml"}
DEMO_TIMESTEPS = {"sac": 60_000, "td3": 60_000, "tqc": 60_000}
DEMO_ALGOS = ("ppo", "sac", "td3", "tqc")
DEMO_EVAL_EPISODES = 3  # episodes of each EvalCallback evaluation while training
#: The deployable baselines the report's verdicts compare the learned agent with, weakest
#: first (the feedback controllers, then ``identified_feedforward``).
VERDICT_BASELINES = ("integral", "cascade", "calibrating_cascade", "identified_feedforward")


def demo_config(algo: str) -> Path:
    """The hyperparameter file the demo trains ``algo`` with."""
    return DEMO_CONFIGS.get(algo) or default_config_path(algo, DEMO_ENV)


def demo_timesteps(algo: str) -> int:
    """The demo's default training budget of ``algo`` (its demo config's ``n_timesteps``)."""
    if algo in DEMO_TIMESTEPS:
        return DEMO_TIMESTEPS[algo]
    raw = load_yaml(demo_config(algo))
    return int(raw[DEMO_ENV]["n_timesteps"])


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


def mean_rms_mm(episodes_csv: Path) -> dict[str, float]:
    """Mean RMS tracking error in mm of every policy in an ``episodes.csv``."""
    sums: dict[str, list[float]] = {}
    with open(episodes_csv, newline="") as fh:
        for row in csv.DictReader(fh):
            sums.setdefault(row["policy"], []).append(1e3 * float(row["rms_error_m"]))
    return {name: sum(v) / len(v) for name, v in sums.items()}


def verdict(rms_mm: dict[str, float], learned: str, baseline: str = "integral") -> str:
    """One sentence: the learned agent's mean RMS error against the ``baseline``'s."""
    mine, ref = rms_mm[learned], rms_mm[baseline]
    change = 100 * (ref - mine) / ref
    word, how = ("beats", "lower") if mine < ref else ("does not beat", "higher")
    return (
        f"The learned agent `{learned}` {word} the `{baseline}` baseline: RMS error "
        f"{mine:.3f} mm vs {ref:.3f} mm ({abs(change):.0f} % {how})."
    )

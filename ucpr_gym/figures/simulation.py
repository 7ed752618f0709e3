"""Plot a simulated run in the style of the paper's Figs. 18-21 (matplotlib Agg, no pybullet)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ucpr_gym.model.kinematics import cable_lengths, make_q  # noqa: E402
from ucpr_gym.params import RobotParams  # noqa: E402
from ucpr_gym.planning.paths.reference import Reference  # noqa: E402

__all__ = ["plot_simulation"]


def plot_simulation(
    path: Path,
    trace,
    unplanned_trace,
    robot: RobotParams,
    reference: Reference,
    unplanned: Reference,
    method: str,
    units: str = "m",
) -> None:
    """Four panels: cable lengths (simulated, planned, unplanned), tensions (simulated,
    inverse dynamics, unplanned simulated), the 3-D path vs the reference, tracking error."""
    k = 1000.0 if units == "mm" else 1.0
    t = trace.t_s
    planned_l = cable_lengths(robot, make_q(reference.sample(t)[0]))
    unplanned_l = cable_lengths(robot, make_q(unplanned.sample(unplanned_trace.t_s)[0]))
    colours = ("tab:blue", "tab:orange", "tab:green")
    fig = plt.figure(figsize=(13, 9))
    ax_l = fig.add_subplot(2, 2, 1)
    ax_t = fig.add_subplot(2, 2, 2)
    ax_p = fig.add_subplot(2, 2, 3, projection="3d")
    ax_e = fig.add_subplot(2, 2, 4)
    for i, c in enumerate(colours):
        ax_l.plot(t, trace.cable_length_m[:, i] * k, color=c, lw=1.5, label=f"l{i + 1} simulated")
        ax_l.plot(t, planned_l[:, i] * k, color=c, ls="--", lw=1, label=f"l{i + 1} {method}")
        ax_l.plot(
            unplanned_trace.t_s,
            unplanned_l[:, i] * k,
            color=c,
            ls=":",
            lw=1,
            label=f"l{i + 1} unplanned",
        )
        ax_t.plot(
            unplanned_trace.t_s,
            unplanned_trace.tension_n[:, i],
            color=c,
            lw=0.6,
            alpha=0.45,
            label=f"T{i + 1} unplanned (simulated)",
        )
        ax_t.plot(t, trace.tension_n[:, i], color=c, lw=1.5, label=f"T{i + 1} simulated")
        ax_t.plot(
            t,
            trace.tension_model_n[:, i],
            color="k",
            ls="--",
            lw=0.8,
            label="inverse dynamics" if i == 0 else None,
        )
    ax_l.set(xlabel="t [s]", ylabel=f"cable length [{units}]", title="Cable lengths")
    ax_t.set(xlabel="t [s]", ylabel="tension [N]", title="Cable tensions")
    ax_l.legend(fontsize=7, ncol=3)
    ax_t.legend(fontsize=7, ncol=2)
    ax_p.plot(*(trace.p_ref_m * k).T, "k--", lw=1, label=f"reference ({method})")
    ax_p.plot(*(trace.p_m * k).T, color="tab:red", lw=1.2, label="simulated")
    ax_p.set(
        xlabel=f"x [{units}]",
        ylabel=f"y [{units}]",
        zlabel=f"z [{units}]",
        title="End-effector path",
    )
    ax_p.legend(fontsize=8)
    for tr, name, style in (
        (trace, f"{method} (simulated)", "-"),
        (unplanned_trace, "unplanned (simulated)", ":"),
    ):
        err = np.linalg.norm(tr.p_m - tr.p_ref_m, axis=1) * 1000.0
        ax_e.plot(tr.t_s, err, ls=style, label=name)
    ax_e.set(xlabel="t [s]", ylabel="|p - p_ref| [mm]", title="Tracking error", yscale="log")
    ax_e.legend(fontsize=8)
    fig.suptitle(f"Simulated {method} loop at speed {reference.speed:g}")
    fig.tight_layout()
    fig.savefig(path, dpi=110, format="png")
    plt.close(fig)

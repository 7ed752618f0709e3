"""Figures in the style of the paper (matplotlib, Agg backend; imported only when plotting)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ucpr_gym.planning.paths.table import PlanTable  # noqa: E402

__all__ = ["plot_plan"]

_SCALE = {"m": 1.0, "mm": 1000.0}


def plot_plan(
    out: Path,
    planned: PlanTable,
    unplanned: PlanTable | None,
    method: str,
    units: str = "m",
    topp=None,
) -> None:
    """Position, velocity, acceleration, jerk per axis (planned vs unplanned), lengths, tensions
    and the 3-D path; with ``topp`` (a :class:`~ucpr_gym.planning.timing.topp.ToppPlan`) also ṡ(s)
    against its limit curve."""
    k = _SCALE[units]
    rows = [
        ("p_m", "position", units),
        ("v_m_s", "velocity", f"{units}/s"),
        ("a_m_s2", "acceleration", f"{units}/s²"),
    ]
    if planned.j_m_s3 is not None:
        rows.append(("j_m_s3", "jerk", f"{units}/s³"))
    n_rows = len(rows) + 1 + (topp is not None)
    fig = plt.figure(figsize=(12, 2.7 * n_rows), constrained_layout=True)
    grid = fig.add_gridspec(n_rows, 3)
    last = len(rows)  # the row of lengths, tensions and the 3-D path
    first = fig.add_subplot(grid[0, 0])
    axes = {(0, 0): first}
    for r in range(last + 1):
        for c in range(3 if r < last else 2):
            if (r, c) != (0, 0):
                axes[r, c] = fig.add_subplot(grid[r, c], sharex=first)
    for r, (attr, label, unit) in enumerate(rows):
        for c, axis_name in enumerate("XYZ"):
            ax = axes[r, c]
            if unplanned is not None and getattr(unplanned, attr) is not None:
                ax.plot(
                    unplanned.t_s,
                    k * getattr(unplanned, attr)[:, c],
                    "k--",
                    lw=1,
                    label="unplanned",
                )
            ax.plot(planned.t_s, k * getattr(planned, attr)[:, c], "b-", lw=1.2, label=method)
            ax.set_ylabel(f"{axis_name} {label} [{unit}]")
            ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize=8)
    colors = ("tab:red", "tab:green", "tab:blue")
    for i in range(3):
        if unplanned is not None:
            axes[last, 0].plot(
                unplanned.t_s, k * unplanned.lengths_m[:, i], "--", color=colors[i], lw=0.8
            )
            axes[last, 1].plot(
                unplanned.t_s, unplanned.tensions_n[:, i], "--", color=colors[i], lw=0.8
            )
        axes[last, 0].plot(
            planned.t_s, k * planned.lengths_m[:, i], color=colors[i], label=f"cable {i + 1}"
        )
        axes[last, 1].plot(
            planned.t_s, planned.tensions_n[:, i], color=colors[i], label=f"cable {i + 1}"
        )
    axes[last, 0].set_ylabel(f"cable length [{units}]")
    axes[last, 1].set_ylabel("tension [N]")
    axes[last, 0].legend(fontsize=8)
    axes[last, 1].legend(fontsize=8, title="dashed: unplanned" if unplanned else None)
    ax3 = fig.add_subplot(grid[last, 2], projection="3d")
    if unplanned is not None:
        ax3.plot(*(k * unplanned.p_m.T), "k--", lw=0.8, label="unplanned")
    ax3.plot(*(k * planned.p_m.T), "b-", lw=1.2, label=method)
    for setter, name in ((ax3.set_xlabel, "x"), (ax3.set_ylabel, "y"), (ax3.set_zlabel, "z")):
        setter(f"{name} [{units}]", fontsize=8)
    ax3.legend(fontsize=7, loc="upper left")
    for c in range(2):
        axes[last, c].set_xlabel("t [s]")
        axes[last, c].grid(alpha=0.3)
    if topp is not None:
        ax = fig.add_subplot(grid[-1, :])
        ax.plot(k * topp.s_m, k * topp.sd_limit_m_s, "r-", lw=1, label="limit (largest feasible ṡ)")
        ax.plot(k * topp.s_m, k * topp.sd_m_s, "b-", lw=1.2, label="ṡ of the plan")
        ax.set_xlabel(f"arc length s [{units}]")
        ax.set_ylabel(f"ṡ [{units}/s]")
        ax.set_ylim(0, 1.3 * k * topp.sd_m_s.max())
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    versus = " vs unplanned (dashed)" if unplanned is not None else ""
    fig.suptitle(f"UCPR reference: {method}{versus}")
    fig.savefig(out, dpi=80, format="png")
    plt.close(fig)

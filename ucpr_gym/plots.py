"""Figures in the style of the paper (matplotlib, Agg backend; imported only when plotting)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ucpr_gym.planning.table import PlanTable  # noqa: E402

__all__ = ["plot_plan"]

_SCALE = {"m": 1.0, "mm": 1000.0}


def plot_plan(
    out: Path, planned: PlanTable, unplanned: PlanTable | None, method: str, units: str = "m"
) -> None:
    """Position, velocity, acceleration per axis (planned vs unplanned), lengths and tensions."""
    k = _SCALE[units]
    fig, axes = plt.subplots(4, 3, figsize=(12, 11), sharex=True, constrained_layout=True)
    rows = (
        ("p_m", "position", units),
        ("v_m_s", "velocity", f"{units}/s"),
        ("a_m_s2", "acceleration", f"{units}/s²"),
    )
    for r, (attr, label, unit) in enumerate(rows):
        for c, axis_name in enumerate("XYZ"):
            ax = axes[r, c]
            if unplanned is not None:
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
            axes[3, 0].plot(
                unplanned.t_s, k * unplanned.lengths_m[:, i], "--", color=colors[i], lw=0.8
            )
            axes[3, 1].plot(
                unplanned.t_s, unplanned.tensions_n[:, i], "--", color=colors[i], lw=0.8
            )
        axes[3, 0].plot(
            planned.t_s, k * planned.lengths_m[:, i], color=colors[i], label=f"cable {i + 1}"
        )
        axes[3, 1].plot(
            planned.t_s, planned.tensions_n[:, i], color=colors[i], label=f"cable {i + 1}"
        )
    axes[3, 0].set_ylabel(f"cable length [{units}]")
    axes[3, 1].set_ylabel("tension [N]")
    axes[3, 0].legend(fontsize=8)
    ax = axes[3, 2]
    ax.remove()
    ax3 = fig.add_subplot(4, 3, 12, projection="3d")
    if unplanned is not None:
        ax3.plot(*(k * unplanned.p_m.T), "k--", lw=0.8)
    ax3.plot(*(k * planned.p_m.T), "b-", lw=1.2)
    ax3.set_title(f"path [{units}]", fontsize=9)
    for ax in axes[3, :2]:
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
    fig.suptitle(f"UCPR reference: {method} vs unplanned (dashed)")
    fig.savefig(out, dpi=90, format="png")
    plt.close(fig)

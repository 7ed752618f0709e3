"""Evaluation figures (matplotlib, Agg): learning curves, tracking error, cable tensions and
lengths vs the reference (paper Figs. 18-20 style), 3-D path vs reference (Fig. 7/21 style)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["plot_evaluation", "plot_learning_curves"]


def _series(trace: list[dict[str, Any]], key: str) -> np.ndarray:
    return np.array([np.asarray(step[key], dtype=float) for step in trace])


def plot_learning_curves(out: Path, run_dirs: list[Path]) -> Path | None:
    """Mean evaluation return vs timesteps from each run's ``evaluations.npz``."""
    found = []
    for run in run_dirs:
        run = Path(run)
        f = (run if run.is_dir() else run.parent) / "evaluations.npz"
        if f.is_file():
            found.append((run, np.load(f)))
    if not found:
        return None
    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    for run, data in found:
        r = data["results"]
        ax.errorbar(
            data["timesteps"],
            r.mean(axis=1),
            yerr=r.std(axis=1),
            capsize=2,
            label=Path(run).name if Path(run).is_dir() else Path(run).parent.name,
        )
    ax.set_xlabel("timesteps")
    ax.set_ylabel("evaluation return")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    path = Path(out) / "learning_curve.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def plot_evaluation(
    out: Path, traces: dict[str, list[dict[str, Any]]], run_dirs: list[Path]
) -> list[Path]:
    """All evaluation figures into ``out``; returns the files written."""
    out = Path(out)
    written = []
    lc = plot_learning_curves(out, run_dirs)
    if lc is not None:
        written.append(lc)
    if not traces:
        return written
    first = next(iter(traces.values()))
    t_ref = _series(first, "t_s")
    fig, ax = plt.subplots(figsize=(7, 4), constrained_layout=True)
    for name, trace in traces.items():
        ax.plot(_series(trace, "t_s"), 1e3 * _series(trace, "tracking_error_m"), lw=1, label=name)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("tracking error [mm]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    written.append(out / "tracking_error.png")
    fig.savefig(written[-1], dpi=90)
    plt.close(fig)

    if "reference_cable_length_m" in first[0]:
        written.append(_plot_cables(out, traces, first, t_ref))
    if "p_ref_m" in first[0]:
        written.append(_plot_path(out, traces, first))
    return written


def _plot_cables(
    out: Path,
    traces: dict[str, list[dict[str, Any]]],
    first: list[dict[str, Any]],
    t_ref: np.ndarray,
) -> Path:
    """Cable lengths and tensions vs the planned ones (paper Figs. 18-20 style)."""
    fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex=True, constrained_layout=True)
    ref_len, ref_t = (
        _series(first, "reference_cable_length_m"),
        _series(first, "reference_tension_n"),
    )
    for i in range(3):
        axes[i, 0].plot(t_ref, 1e3 * ref_len[:, i], "b-", lw=1.5, label="planned")
        axes[i, 1].plot(t_ref, ref_t[:, i], "b-", lw=1.5, label="planned (inverse dynamics)")
        for name, trace in traces.items():
            t = _series(trace, "t_s")
            axes[i, 0].plot(t, 1e3 * _series(trace, "cable_length_m")[:, i], lw=0.8, label=name)
            axes[i, 1].plot(t, _series(trace, "tensions_n")[:, i], lw=0.8, label=name)
        axes[i, 0].set_ylabel(f"cable {i + 1} length [mm]")
        axes[i, 1].set_ylabel(f"cable {i + 1} tension [N]")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    axes[0, 1].legend(fontsize=7)
    axes[2, 0].set_xlabel("t [s]")
    axes[2, 1].set_xlabel("t [s]")
    path = out / "cables.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _plot_path(
    out: Path, traces: dict[str, list[dict[str, Any]]], first: list[dict[str, Any]]
) -> Path:
    """3-D path of every policy vs the reference (paper Fig. 21 style)."""
    fig = plt.figure(figsize=(6, 5), constrained_layout=True)
    ax3 = fig.add_subplot(projection="3d")
    ax3.plot(*(1e3 * _series(first, "p_ref_m").T), "b-", lw=1.5, label="reference")
    for name, trace in traces.items():
        ax3.plot(*(1e3 * _series(trace, "p_m").T), lw=0.8, label=name)
    ax3.set_xlabel("x [mm]")
    ax3.set_ylabel("y [mm]")
    ax3.set_zlabel("z [mm]")
    ax3.legend(fontsize=7)
    path = out / "path_3d.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path

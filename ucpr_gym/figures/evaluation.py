"""Evaluation figures (matplotlib, Agg): learning curves with the scripted baselines' returns,
interval estimates per metric, tracking error, cable tensions and lengths vs the reference
(paper Figs. 18-20 style) and the 3-D path vs the reference (Fig. 7/21 style).

Every figure's title names the env id, the policies and the episode (evaluation seed) it shows.
``meta`` is the dict :func:`ucpr_gym.evaluation.reporting.markdown` takes (``env_id``, ``seeds``).
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ucpr_gym.durable import naming_file  # noqa: E402
from ucpr_gym.errors import CliError  # noqa: E402
from ucpr_gym.evaluation.loop import TABLE_COLUMNS  # noqa: E402
from ucpr_gym.evaluation.pretrained import read_run_config, run_files  # noqa: E402
from ucpr_gym.evaluation.reporting import OVER_EPISODES  # noqa: E402

__all__ = [
    "interval_figure",
    "learning_curve_figure",
    "plot_evaluation",
    "plot_learning_curves",
    "tracking_figure",
]


def _series(trace: list[dict[str, Any]], key: str) -> np.ndarray:
    return np.array([np.asarray(step[key], dtype=float) for step in trace])


def _title(text: str, width: int = 95) -> str:
    return textwrap.fill(text, width)


def _run_folder(run: str) -> Path | None:
    """A run value's folder (``model.zip`` → its folder; ``pretrained:`` names resolved)."""
    try:
        return run_files(run)[1]
    except CliError:
        return None


def learning_curve_figure(policies: Sequence[Any], meta: dict[str, Any]) -> Figure | None:
    """Mean evaluation return vs timesteps from each learned run's ``evaluations.npz`` (written
    when training had ``--eval-freq`` > 0), one line per run labelled ``algo: run folder``; the
    scripted baselines' mean returns on the evaluation seeds as dashed horizontal lines."""
    found, seen = [], set()
    for p in policies:
        for run in () if p.scripted else p.runs:
            folder = _run_folder(run)
            if folder is None or folder.resolve() in seen:
                continue
            seen.add(folder.resolve())
            if (folder / "evaluations.npz").is_file():
                cfg_file = folder / "config.yml"
                algo = read_run_config(cfg_file).get("algo", "model")
                found.append((f"{algo}: {run}", np.load(folder / "evaluations.npz")))
    if not found:
        return None
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    for label, data in found:
        r = data["results"]
        ax.errorbar(data["timesteps"], r.mean(axis=1), yerr=r.std(axis=1), capsize=2, label=label)
    for p in policies:
        if p.scripted:
            mean_return = float(np.mean(p.results[0].values("episode_return")))
            ax.axhline(mean_return, ls="--", lw=1, color="0.4")
            ax.annotate(
                p.label,
                (1.0, mean_return),
                xycoords=("axes fraction", "data"),
                ha="right",
                va="bottom",
                fontsize=7,
                color="0.3",
            )
    ax.set_xlabel("timesteps")
    ax.set_ylabel("evaluation return")
    ax.set_title(
        _title(
            f"Learning curves on {meta['env_id']}: EvalCallback return (mean ± std over its "
            f"episodes, training seed + 1000…); dashed: scripted baselines' mean return on "
            f"evaluation seeds {meta['seeds'][0]}–{meta['seeds'][-1]}"
        ),
        fontsize=9,
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return fig


def plot_learning_curves(out: Path, policies: Sequence[Any], meta: dict[str, Any]) -> Path | None:
    """``learning_curve.png`` (:func:`learning_curve_figure`), or None without any curve."""
    fig = learning_curve_figure(policies, meta)
    return None if fig is None else _save(fig, Path(out) / "learning_curve.png")


def interval_figure(policies: Sequence[Any], meta: dict[str, Any]) -> Figure | None:
    """One panel per metric: each policy's estimate with its 95 % interval (● IQM across
    training seeds, ■ mean over episodes) of the table's metrics (``meta["metrics"]``, default
    all); those not finite for every policy or equal for all are left out; None if none is
    left."""
    rows = {p.label: p for p in policies}
    panels = []
    wanted = meta.get("metrics")
    for metric, heading, scale in TABLE_COLUMNS:
        if wanted is not None and metric not in wanted:
            continue
        est = np.array([p.estimate(metric) for p in rows.values()]) * scale
        if np.all(np.isfinite(est)) and np.ptp(est) > 0:
            panels.append((heading, est))
    if not panels:
        return None
    ncols = min(3, len(panels))
    nrows = -(-len(panels) // ncols)
    fig, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(4 * ncols, 0.5 + (0.35 * len(rows) + 1) * nrows),
        squeeze=False,
        sharey=True,
        constrained_layout=True,
    )
    y = np.arange(len(rows))[::-1]
    kinds = [p.interval_kind for p in rows.values()]
    for ax, (heading, est) in zip(axes.flat, panels, strict=False):
        for k in range(len(rows)):
            marker = "s" if kinds[k] == OVER_EPISODES else "o"
            ax.errorbar(
                est[k, 0],
                y[k],
                xerr=[[est[k, 0] - est[k, 1]], [est[k, 2] - est[k, 0]]],
                fmt=marker,
                color=f"C{k % 10}",
                capsize=3,
            )
        ax.set_title(heading, fontsize=9)
        ax.grid(alpha=0.3, axis="x")
    for ax in axes.flat[len(panels) :]:
        ax.axis("off")
    axes[0, 0].set_yticks(y, list(rows))
    fig.suptitle(
        _title(
            f"Estimates with 95 % CIs on {meta['env_id']}, evaluation seeds "
            f"{meta['seeds'][0]}–{meta['seeds'][-1]} ({len(meta['seeds'])} episodes per run): "
            "● IQM across training seeds, ■ mean over episodes"
        ),
        fontsize=10,
    )
    return fig


def tracking_figure(traces: dict[str, list[dict[str, Any]]], meta: dict[str, Any]) -> Figure:
    """Tracking error over the first evaluation episode, one line per policy."""
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    for name, trace in traces.items():
        ax.plot(_series(trace, "t_s"), 1e3 * _series(trace, "tracking_error_m"), lw=1, label=name)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("tracking error [mm]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(_title(f"Tracking error: {_episode(traces, meta)}"), fontsize=9)
    return fig


def _episode(traces: dict[str, Any], meta: dict[str, Any]) -> str:
    """``<policies> on <env>, episode seed <s>`` (multi-seed policies: their first run)."""
    return f"{', '.join(traces)} on {meta['env_id']}, episode seed {meta['seeds'][0]}" + (
        " (learned policies: their first run folder)" if meta.get("multi_seed") else ""
    )


def _save(fig: Figure, path: Path) -> Path:
    with naming_file(path):
        fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def plot_evaluation(
    out: Path,
    traces: dict[str, list[dict[str, Any]]],
    policies: Sequence[Any],
    meta: dict[str, Any],
) -> list[Path]:
    """All evaluation figures into ``out``; returns the files written."""
    out = Path(out)
    meta = {**meta, "multi_seed": any(len(p.results) > 1 for p in policies)}
    written = []
    lc = plot_learning_curves(out, policies, meta)
    if lc is not None:
        written.append(lc)
    iv = interval_figure(policies, meta)
    if iv is not None:
        written.append(_save(iv, out / "intervals.png"))
    if not traces:
        return written
    first = next(iter(traces.values()))
    written.append(_save(tracking_figure(traces, meta), out / "tracking_error.png"))
    if "reference_cable_length_m" in first[0]:
        written.append(_save(cables_figure(traces, meta), out / "cables.png"))
    if "p_ref_m" in first[0]:
        written.append(_save(path_figure(traces, meta), out / "path_3d.png"))
    return written


def cables_figure(traces: dict[str, list[dict[str, Any]]], meta: dict[str, Any]) -> Figure:
    """Cable lengths and tensions vs the planned ones (paper Figs. 18-20 style)."""
    first = next(iter(traces.values()))
    t_ref = _series(first, "t_s")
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
    fig.suptitle(_title(f"Cable lengths and tensions: {_episode(traces, meta)}", 120), fontsize=10)
    return fig


def path_figure(traces: dict[str, list[dict[str, Any]]], meta: dict[str, Any]) -> Figure:
    """3-D path of every policy vs the reference (paper Fig. 21 style)."""
    first = next(iter(traces.values()))
    fig = plt.figure(figsize=(6.5, 5.5), constrained_layout=True)
    ax3 = fig.add_subplot(projection="3d")
    ax3.plot(*(1e3 * _series(first, "p_ref_m").T), "b-", lw=1.5, label="reference")
    for name, trace in traces.items():
        ax3.plot(*(1e3 * _series(trace, "p_m").T), lw=0.8, label=name)
    ax3.set_xlabel("x [mm]")
    ax3.set_ylabel("y [mm]")
    ax3.set_zlabel("z [mm]")
    ax3.legend(fontsize=7)
    ax3.set_title(_title(f"End-effector path: {_episode(traces, meta)}", 70), fontsize=9)
    return fig

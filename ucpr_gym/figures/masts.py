"""Figures of a masts evaluation (matplotlib, Agg), from the first episode of every policy.

- ``masts_clearance.png``: per cable, the clearance to the nearest obstacle over time, with
  the safe clearance (the reward's) and contact (0) lines;
- ``masts_state.png``: the measured mast angles and heights (offsets from nominal) over time,
  with the targets each policy held;
- ``masts_path_3d_<policy>.png``: the end-effector path, the whole reference (also when the
  episode ended early), the obstacles and the cables at the closest approach.

Every figure's title names the policies, the env id and the episode (seed, bank layout).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import ucpr_gym  # noqa: E402, F401 - registers the ids
from ucpr_gym.durable import naming_file  # noqa: E402
from ucpr_gym.geometry import Box, Cylinder, Obstacle, Sphere  # noqa: E402
from ucpr_gym.masts.planner import pulleys  # noqa: E402
from ucpr_gym.model.kinematics import attachment_offsets  # noqa: E402

__all__ = ["episode_scene", "plot_masts"]

_MAST_NAMES = ("angle 1", "angle 2", "angle 3", "height 1", "height 2", "height 3")


def _series(trace: list[dict[str, Any]], key: str) -> np.ndarray:
    return np.array([np.asarray(step[key], dtype=float) for step in trace])


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)


def episode_scene(
    env_id: str, env_kwargs: dict[str, Any], seed: int, options: dict[str, Any] | None
) -> dict[str, Any]:
    """The whole reference (N, 3), the obstacles, the robot and the safe clearance of the
    episode ``reset(seed, options)`` starts (a fresh env, so the plots need no policy)."""
    env = gym.make(env_id, **env_kwargs)
    try:
        env.reset(seed=int(seed), options=options)
        base = env.unwrapped
        return {
            "p_ref_m": np.asarray(base.generator.p_m, dtype=float).copy(),
            "t_ref_s": np.arange(len(base.generator.p_m)) * base.dt,
            "obstacles": tuple(base.obstacles),
            "robot": base.nominal,
            "safe_clearance_m": float(base.safe_clearance_m),
        }
    finally:
        env.close()


def _episode_label(env_id: str, seed: int, options: dict[str, Any] | None) -> str:
    layout = (options or {}).get("bank_index")
    return f"{env_id}, episode seed {seed}" + (
        f", bank layout {layout}" if layout is not None else ""
    )


def plot_masts(
    out: Path,
    traces: dict[str, list[dict[str, Any]]],
    env_id: str,
    env_kwargs: dict[str, Any],
    seed: int,
    layouts: Sequence[dict[str, Any] | None] | None = None,
) -> list[Path]:
    """Every masts figure of the first episode (``seed``, ``layouts[0]``) into ``out``."""
    out = Path(out)
    traces = {k: v for k, v in traces.items() if v}
    if not traces:
        return []
    options = layouts[0] if layouts else None
    scene = episode_scene(env_id, env_kwargs, seed, options)
    label = _episode_label(env_id, seed, options)
    return [
        _plot_clearance(out, traces, scene, label),
        _plot_state(out, traces, label),
        *(_plot_path(out, name, trace, scene, label) for name, trace in traces.items()),
    ]


def _plot_clearance(
    out: Path, traces: dict[str, list[dict[str, Any]]], scene: dict[str, Any], label: str
) -> Path:
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True, constrained_layout=True)
    for name, trace in traces.items():
        t, c = _series(trace, "t_s"), 1e3 * _series(trace, "cable_clearance_m")
        for i, ax in enumerate(axes):
            ax.plot(t, np.minimum(c[:, i], 300.0), ".-", lw=1, ms=3, label=name)
    for i, ax in enumerate(axes):
        ax.axhline(1e3 * scene["safe_clearance_m"], color="g", ls="--", lw=1, label="safe")
        ax.axhline(0.0, color="r", ls="-", lw=1, label="contact")
        ax.set_ylabel(f"cable {i + 1} clearance [mm]")
        ax.set_xlim(0, scene["t_ref_s"][-1])
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=3)
    axes[-1].set_xlabel("t [s] (sampled at each decision's end; capped at 300 mm)")
    fig.suptitle(f"cable clearance: {', '.join(traces)} on {label}", fontsize=9)
    path = out / "masts_clearance.png"
    with naming_file(path):
        fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _plot_state(out: Path, traces: dict[str, list[dict[str, Any]]], label: str) -> Path:
    fig, axes = plt.subplots(3, 2, figsize=(10, 7), sharex=True, constrained_layout=True)
    for name, trace in traces.items():
        t, m = _series(trace, "t_s"), _series(trace, "mast_measured")
        target = _series(trace, "mast_target") if "mast_target" in trace[0] else None
        for j in range(6):
            ax = axes[j % 3, j // 3]
            scale = np.degrees(1.0) if j < 3 else 1e3
            (line,) = ax.plot(t, scale * m[:, j], lw=1, label=f"{name} (measured)")
            if target is not None:
                ax.step(
                    t,
                    scale * target[:, j],
                    where="pre",
                    lw=0.7,
                    ls=":",
                    color=line.get_color(),
                    label=f"{name} (target)",
                )
    for j in range(6):
        ax = axes[j % 3, j // 3]
        ax.set_ylabel(f"{_MAST_NAMES[j]} [{'deg' if j < 3 else 'mm'}]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    axes[2, 0].set_xlabel("t [s]")
    axes[2, 1].set_xlabel("t [s]")
    fig.suptitle(
        f"mast angles and heights (offsets from nominal): {', '.join(traces)} on {label}",
        fontsize=9,
    )
    path = out / "masts_state.png"
    with naming_file(path):
        fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _obstacle_wire(ax: Any, obstacle: Obstacle) -> None:
    """Wireframe of one obstacle (mm)."""
    c = 1e3 * np.asarray(obstacle.center_m, dtype=float)
    kw = dict(color="0.35", lw=0.8)
    if isinstance(obstacle, Cylinder):
        r, h = 1e3 * obstacle.radius_m, 1e3 * obstacle.height_m
        a = np.linspace(0, 2 * np.pi, 40)
        for z in (c[2] - h / 2, c[2] + h / 2):
            ax.plot(c[0] + r * np.cos(a), c[1] + r * np.sin(a), np.full_like(a, z), **kw)
        for a0 in np.linspace(0, 2 * np.pi, 8, endpoint=False):
            x, y = c[0] + r * np.cos(a0), c[1] + r * np.sin(a0)
            ax.plot([x, x], [y, y], [c[2] - h / 2, c[2] + h / 2], **kw)
    elif isinstance(obstacle, Box):
        hx, hy, hz = 1e3 * np.asarray(obstacle.half_extents_m, dtype=float)
        cy, sy = np.cos(obstacle.yaw_rad), np.sin(obstacle.yaw_rad)
        corners = np.array(
            [[sx * hx, sy_ * hy] for sx, sy_ in ((-1, -1), (1, -1), (1, 1), (-1, 1), (-1, -1))]
        )
        xy = c[:2] + corners @ np.array([[cy, sy], [-sy, cy]])
        for z in (c[2] - hz, c[2] + hz):
            ax.plot(xy[:, 0], xy[:, 1], np.full(len(xy), z), **kw)
        for x, y in xy[:4]:
            ax.plot([x, x], [y, y], [c[2] - hz, c[2] + hz], **kw)
    elif isinstance(obstacle, Sphere):
        r = 1e3 * obstacle.radius_m
        a = np.linspace(0, 2 * np.pi, 40)
        for plane in range(3):
            pts = np.zeros((len(a), 3))
            pts[:, plane] = r * np.cos(a)
            pts[:, (plane + 1) % 3] = r * np.sin(a)
            ax.plot(*(c + pts).T, **kw)


def _plot_path(
    out: Path, name: str, trace: list[dict[str, Any]], scene: dict[str, Any], label: str
) -> Path:
    fig = plt.figure(figsize=(7, 6), constrained_layout=True)
    ax = fig.add_subplot(projection="3d")
    ax.plot(*(1e3 * scene["p_ref_m"].T), "b-", lw=1.2, label="reference (whole loop)")
    p = _series(trace, "p_m")
    ax.plot(*(1e3 * p.T), "C1-", lw=1.0, label=f"{name} ({len(trace)} steps)")
    for obstacle in scene["obstacles"]:
        _obstacle_wire(ax, obstacle)
    clear = _series(trace, "min_clearance_m")
    k = int(np.argmin(clear))
    robot = scene["robot"]
    top = pulleys(robot, _series(trace, "mast_measured")[k])  # (3, 3)
    bottom = p[k] + attachment_offsets(robot)
    for i in range(3):
        seg = 1e3 * np.stack([top[i], bottom[i]])
        ax.plot(*seg.T, "k-", lw=0.9, label="cables at closest approach" if i == 0 else None)
    ax.scatter(*(1e3 * top.T), color="k", s=12)
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_zlabel("z [mm]")
    ax.legend(fontsize=7)
    ax.set_title(
        f"{name} on {label}\nclosest approach {1e3 * clear[k]:.1f} mm at t = "
        f"{float(trace[k]['t_s']):.1f} s",
        fontsize=9,
    )
    path = out / f"masts_path_3d_{_safe(name)}.png"
    with naming_file(path):
        fig.savefig(path, dpi=90)
    plt.close(fig)
    return path

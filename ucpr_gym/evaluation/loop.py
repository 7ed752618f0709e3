"""One evaluation loop for every policy, scripted or learned, on the same seeds (docs/design.md §4).

A policy has ``name``, ``reset()`` and ``act(obs, info) -> action``. The loop reads the metrics
from the environment's per-step ``info`` (the contract every UCPR environment keeps):

=====================  ==========================================================
``tracking_error_m``   |p_true − p_reference| after the step (m)
``path_error_m``       |p_true − p_given_path| (the unplanned path at that time, m)
``tensions_n``         true cable tensions (3,) (N)
``tension_rate_n_s``   their rate of change over the step (3,) (N/s)
``n_slack``            cables that went slack during the step
``min_clearance_m``    (optional) smallest cable–obstacle clearance (m)
``n_collisions``       (optional) cables touching an obstacle
``mast_motion``        (optional) |Δ mast joint| moved in the step (6,) (rad, m)
``decision_slack_steps``  (optional) control steps with a slack cable in the step (v1)
``bank_index``         (optional, reset info) the scenario-bank layout of the episode
``is_success``         at the last step: the task's success criterion
=====================  ==========================================================

Besides the env's metrics the loop times the policy itself (wall clock): ``policy_setup_s``
is its ``reset()`` (where a planner builds its plan) and ``compute_per_decision_s`` is
setup / steps + the median time of one ``act`` (the median, so that a busy machine's
scheduling spikes do not decide it) — per decision on ``UCPR-Masts-v1``, whose step is one.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, fields
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

__all__ = [
    "MASTS_METRICS",
    "InfoAccumulator",
    "METRICS",
    "TABLE_COLUMNS",
    "TIMINGS",
    "EpisodeMetrics",
    "EvaluationResult",
    "Policy",
    "evaluate",
    "results_markdown",
    "run_episode",
]


class Policy(Protocol):
    """What the evaluation loop needs of a policy."""

    name: str

    def reset(self) -> None:
        """Forget everything from the previous episode."""

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """The action for this observation (``info`` is the last reset/step info)."""


@dataclass(frozen=True)
class EpisodeMetrics:
    """Metrics of one episode (SI units).

    ``collision_free``: no cable touched an obstacle; ``whole_loop``: the loop was completed
    (not terminated) with no collision; ``slack_steps``: control steps with a slack cable
    (``slack_events`` counts cable-steps); ``layout``: the scenario-bank index (-1: none).
    """

    seed: int
    steps: int
    episode_return: float
    rms_error_m: float
    max_error_m: float
    rms_path_error_m: float
    max_path_error_m: float
    min_tension_n: float
    max_tension_n: float
    slack_events: int
    tension_ripple_n_s: float
    min_clearance_m: float
    collisions: int
    mast_travel: float
    success: bool
    terminated: bool
    collision_free: bool = True
    whole_loop: bool = False
    slack_steps: int = 0
    # wall clock, not reproducible: left out of == and of the metric files (TIMINGS)
    policy_setup_s: float = field(default=0.0, compare=False)
    compute_per_decision_s: float = field(default=0.0, compare=False)
    layout: int = -1


#: Every averaged metric (the seed and the layout index are labels, not metrics).
METRICS = tuple(f.name for f in fields(EpisodeMetrics) if f.name not in ("seed", "layout"))
#: The metrics that are wall-clock times of the policy, not functions of the episode seed: they
#: are compared by no ``==`` and written to ``compute.csv``, not to the reproducible metric files.
TIMINGS = ("policy_setup_s", "compute_per_decision_s")
#: The columns of the masts tables (docs/results/history.md), in order.
MASTS_METRICS = (
    "collision_free",
    "whole_loop",
    "success",
    "min_clearance_m",
    "slack_steps",
    "tension_ripple_n_s",
    "mast_travel",
    "compute_per_decision_s",
    "policy_setup_s",
)


@dataclass
class InfoAccumulator:
    """The per-step ``info`` metrics of one episode (the contract in the module docstring),
    summed up step by step: :meth:`add` each step's info, :meth:`metrics` at the end. The one
    place these metrics are computed (the evaluation loop, the training's evaluation callback)."""

    err: list[float] = field(default_factory=list)
    path_err: list[float] = field(default_factory=list)
    tensions: list[np.ndarray] = field(default_factory=list)
    rates: list[np.ndarray] = field(default_factory=list)
    slack: int = 0
    slack_steps: int = 0
    clearance: float = math.inf
    collisions: int = 0
    mast_travel: float = 0.0

    def add(self, info: dict[str, Any]) -> None:
        """Count one step's info."""
        self.err.append(float(info["tracking_error_m"]))
        self.path_err.append(float(info["path_error_m"]))
        self.tensions.append(np.asarray(info["tensions_n"], dtype=float))
        self.rates.append(np.asarray(info["tension_rate_n_s"], dtype=float))
        self.slack += int(info["n_slack"])
        self.slack_steps += int(info.get("decision_slack_steps", int(info["n_slack"]) > 0))
        self.clearance = min(self.clearance, float(info.get("min_clearance_m", math.inf)))
        self.collisions += int(info.get("n_collisions", 0))
        self.mast_travel += float(np.sum(np.abs(info.get("mast_motion", 0.0))))

    def metrics(self) -> dict[str, Any]:
        """The episode's metrics so far, by their :class:`EpisodeMetrics` names (≥ 1 step)."""
        err, perr = np.asarray(self.err), np.asarray(self.path_err)
        tens, rates = np.asarray(self.tensions), np.asarray(self.rates)
        return {
            "rms_error_m": float(np.sqrt(np.mean(err**2))),
            "max_error_m": float(err.max()),
            "rms_path_error_m": float(np.sqrt(np.mean(perr**2))),
            "max_path_error_m": float(perr.max()),
            "min_tension_n": float(tens.min()),
            "max_tension_n": float(tens.max()),
            "slack_events": self.slack,
            "tension_ripple_n_s": float(np.sqrt(np.mean(rates**2))),
            "min_clearance_m": self.clearance,
            "collisions": self.collisions,
            "mast_travel": self.mast_travel,
            "slack_steps": self.slack_steps,
        }


def run_episode(
    env: gym.Env,
    policy: Policy,
    seed: int,
    options: dict[str, Any] | None = None,
    trace: list[dict[str, Any]] | None = None,
    frames: list[np.ndarray] | None = None,
) -> EpisodeMetrics:
    """Run one episode from ``env.reset(seed=seed, options=options)`` to its end.

    ``trace`` (a list) receives every step's ``info``; ``frames`` every rendered frame
    (the env must have ``render_mode="rgb_array"``).
    """
    obs, info = env.reset(seed=seed, options=options)
    layout = int(info.get("bank_index", -1))
    t0 = time.perf_counter()
    policy.reset()
    setup_s = time.perf_counter() - t0
    act_s: list[float] = []
    acc = InfoAccumulator()
    total, steps = 0.0, 0
    terminated = truncated = False
    if frames is not None:
        frames.append(env.render())
    while not (terminated or truncated):
        t0 = time.perf_counter()
        action = policy.act(obs, info)
        act_s.append(time.perf_counter() - t0)
        obs, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        steps += 1
        acc.add(info)
        if trace is not None:
            trace.append(info)
        if frames is not None:
            frames.append(env.render())
    return EpisodeMetrics(
        seed=int(seed),
        steps=steps,
        episode_return=total,
        **acc.metrics(),
        success=bool(info.get("is_success", False)),
        terminated=bool(terminated),
        collision_free=acc.collisions == 0,
        whole_loop=not terminated and acc.collisions == 0,
        policy_setup_s=setup_s,
        compute_per_decision_s=setup_s / max(steps, 1) + float(np.median(act_s)),
        layout=layout,
    )


@dataclass(frozen=True)
class EvaluationResult:
    """All episodes of one policy, with mean and std of every metric."""

    policy: str
    episodes: tuple[EpisodeMetrics, ...]

    def values(self, metric: str) -> np.ndarray:
        if metric not in METRICS and metric not in TIMINGS:
            raise ValueError(f"unknown metric {metric!r}; valid: {', '.join(METRICS)}")
        return np.array([float(getattr(e, metric)) for e in self.episodes])

    def mean(self, metric: str) -> float:
        return float(np.mean(self.values(metric)))

    def std(self, metric: str) -> float:
        v = self.values(metric)
        if np.all(v == v[0]):  # also for a metric that is inf in every episode (no obstacles)
            return 0.0
        return float(np.std(v))

    def summary(self) -> dict[str, float]:
        """``{metric: mean, metric_std: std}`` for every metric (success as a rate)."""
        out: dict[str, float] = {"policy": self.policy, "episodes": len(self.episodes)}  # type: ignore[dict-item]
        for m in METRICS:
            out[m] = self.mean(m)
            out[f"{m}_std"] = self.std(m)
        return out

    def as_rows(self) -> list[dict[str, Any]]:
        return [
            {"policy": self.policy, **{k: v for k, v in asdict(e).items() if k not in TIMINGS}}
            for e in self.episodes
        ]


def evaluate(
    make_env: Callable[[], gym.Env],
    policy: Policy,
    seeds: Sequence[int],
    options: dict[str, Any] | None = None,
) -> EvaluationResult:
    """Evaluate ``policy`` on one fresh environment over ``seeds`` (same seeds for everyone)."""
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("seeds must not be empty")
    env = make_env()
    try:
        episodes = tuple(run_episode(env, policy, s, options) for s in seeds)
    finally:
        env.close()
    return EvaluationResult(policy.name, episodes)


_TABLE = (
    ("rms_error_m", "RMS err [mm]", 1e3),
    ("max_error_m", "max err [mm]", 1e3),
    ("rms_path_error_m", "RMS path err [mm]", 1e3),
    ("min_tension_n", "min T [N]", 1.0),
    ("max_tension_n", "max T [N]", 1.0),
    ("slack_events", "slack", 1.0),
    ("tension_ripple_n_s", "ripple RMS dT/dt [N/s]", 1.0),
    ("min_clearance_m", "min clearance [mm]", 1e3),
    ("collisions", "collisions", 1.0),
    ("mast_travel", "mast travel", 1.0),
    ("episode_return", "return", 1.0),
    ("success", "success", 1.0),
    ("collision_free", "collision-free", 1.0),
    ("whole_loop", "whole loops", 1.0),
    ("slack_steps", "slack steps", 1.0),
    ("compute_per_decision_s", "compute per decision [ms]", 1e3),
    ("policy_setup_s", "policy setup [s]", 1.0),
)
#: ``(metric, column heading, scale)`` of every results table (also the training reports').
TABLE_COLUMNS = _TABLE


def results_markdown(
    results: Sequence[EvaluationResult], metrics: Sequence[str] | None = None
) -> str:
    """A Markdown table, one row per policy, ``mean ± std`` per metric."""
    cols = [c for c in _TABLE if (c[0] not in TIMINGS if metrics is None else c[0] in metrics)]
    head = "| policy | episodes | " + " | ".join(c[1] for c in cols) + " |"
    lines = [head, "|" + "---|" * (len(cols) + 2)]
    for res in results:
        cells = []
        for name, _, k in cols:
            m, s = k * res.mean(name), k * res.std(name)
            cells.append("n/a" if not math.isfinite(m) else f"{m:.3g} ± {s:.2g}")
        lines.append(f"| {res.policy} | {len(res.episodes)} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"

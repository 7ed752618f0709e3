"""Per-policy statistics of an evaluation and the files ``ucpr evaluate`` writes from them.

A learned policy has one run folder per training seed; its score on each metric is, per seed,
the mean over the evaluation episodes, then the IQM across seeds with a 95 % stratified-bootstrap
interval across seeds (:mod:`ucpr_gym.evaluation.intervals`). A scripted baseline (deterministic
given the episode seed) or a single-seed policy has only evaluation episodes to vary over: its
row is the mean over episodes with a bootstrap interval over episodes, and says so.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ucpr_gym.durable import naming_file
from ucpr_gym.evaluation.intervals import CONFIDENCE, REPS, iqm_ci, mean_ci
from ucpr_gym.evaluation.loop import METRICS, TABLE_COLUMNS, TIMINGS, EvaluationResult

__all__ = [
    "ACROSS_SEEDS",
    "HEADROOM",
    "OVER_EPISODES",
    "ORACLE",
    "PolicyRuns",
    "TRACKING_METRICS",
    "estimate_cell",
    "headroom",
    "markdown",
    "results_table",
    "seeds_text",
    "summary_rows",
    "write_reports",
]

#: The columns of a tracking env's (``UCPR-v0``) results table, as in docs/results/history.md.
TRACKING_METRICS = (
    "rms_error_m",
    "max_error_m",
    "rms_path_error_m",
    "min_tension_n",
    "max_tension_n",
    "slack_events",
    "tension_ripple_n_s",
    "episode_return",
    "success",
)
ACROSS_SEEDS = "across training seeds"
OVER_EPISODES = "over evaluation episodes"
#: The privileged baseline that bounds what a controller can reach (the headroom's floor).
ORACLE = "oracle"
HEADROOM = "headroom_closed"
_HEADROOM_METRIC = "rms_error_m"


@dataclass(frozen=True)
class PolicyRuns:
    """One policy's evaluation: one result per run folder (training seed), or one result for a
    scripted baseline (``runs`` then holds its name)."""

    label: str
    scripted: bool
    runs: tuple[str, ...]
    results: tuple[EvaluationResult, ...]
    training_seeds: tuple[int | None, ...] = ()
    _estimates: dict[str, tuple[float, float, float]] = field(
        default_factory=dict, compare=False, hash=False, repr=False
    )

    @property
    def interval_kind(self) -> str:
        """:data:`ACROSS_SEEDS` with ≥ 2 training seeds, else :data:`OVER_EPISODES`."""
        return ACROSS_SEEDS if not self.scripted and len(self.results) >= 2 else OVER_EPISODES

    @property
    def episodes(self) -> int:
        """Evaluation episodes per run."""
        return len(self.results[0].episodes)

    def per_seed(self, metric: str) -> np.ndarray:
        """Each run's mean over its episodes."""
        return np.array([r.mean(metric) for r in self.results])

    def estimate(self, metric: str) -> tuple[float, float, float]:
        """``(point, lower, upper)``: IQM across seeds, or the mean over episodes, with 95 % CI."""
        if metric not in self._estimates:
            self._estimates[metric] = (
                iqm_ci(self.per_seed(metric))
                if self.interval_kind == ACROSS_SEEDS
                else mean_ci(self.results[0].values(metric))
            )
        return self._estimates[metric]


def headroom(policies: Sequence[PolicyRuns]) -> tuple[str, float, float] | None:
    """``(best scripted name, its RMS error, the oracle's)`` when an ``oracle`` row and another
    scripted row are present, else None."""
    scripted = {p.label: p.estimate(_HEADROOM_METRIC)[0] for p in policies if p.scripted}
    if ORACLE not in scripted or len(scripted) < 2:
        return None
    oracle = scripted.pop(ORACLE)
    best = min(scripted, key=scripted.__getitem__)
    return best, scripted[best], oracle


def _closed(value: float, ref: tuple[str, float, float]) -> float:
    _, best, oracle = ref
    gap = best - oracle
    return (best - value) / gap if gap > 0 and math.isfinite(value) else math.nan


def summary_rows(policies: Sequence[PolicyRuns]) -> list[dict[str, Any]]:
    """One row per policy: ``metric``, ``metric_lo``, ``metric_hi`` for every metric, and the
    share of headroom closed (with its interval) when there is an oracle row."""
    ref = headroom(policies)
    rows = []
    for p in policies:
        row: dict[str, Any] = {
            "policy": p.label,
            "episodes": p.episodes,
            "seeds": len(p.results),
            "kind": "scripted" if p.scripted else "learned",
            "interval": p.interval_kind,
        }
        for m in METRICS:
            row[m], row[f"{m}_lo"], row[f"{m}_hi"] = p.estimate(m)
        if ref is not None:  # higher error → less headroom closed: the bounds swap
            row[HEADROOM] = _closed(row[_HEADROOM_METRIC], ref)
            row[f"{HEADROOM}_lo"] = _closed(row[f"{_HEADROOM_METRIC}_hi"], ref)
            row[f"{HEADROOM}_hi"] = _closed(row[f"{_HEADROOM_METRIC}_lo"], ref)
        rows.append(row)
    return rows


def estimate_cell(value: float, lo: float, hi: float, scale: float) -> str:
    """``value [lo, hi]`` times ``scale`` to 3 significant digits (``n/a`` if not finite)."""
    if not math.isfinite(value):
        return "n/a"
    text = f"{scale * value:.3g}"
    if math.isfinite(lo) and math.isfinite(hi):
        text += f" [{scale * lo:.3g}, {scale * hi:.3g}]"
    return text


def seeds_text(seeds: Sequence[int], dash: str = "–", sep: str = ", ") -> str:
    """``first–last`` (joined by ``dash``) for a consecutive run of seeds, else the seeds
    joined by ``sep``."""
    s = list(seeds)
    consecutive = bool(s) and s == list(range(s[0], s[0] + len(s)))
    return f"{s[0]}{dash}{s[-1]}" if consecutive and len(s) > 1 else sep.join(map(str, s))


def results_table(policies: Sequence[PolicyRuns], metrics: Sequence[str] | None = None) -> str:
    """The Markdown table, one row per policy: ``estimate [95 % CI]`` per metric, the kind of
    interval (``seeds`` or ``episodes``) and, with an oracle row, the share of headroom closed."""
    rows = summary_rows(policies)
    cols = [c for c in TABLE_COLUMNS if metrics is None or c[0] in metrics]
    ref = headroom(policies) is not None
    heads = ["policy", "episodes", "seeds", "interval", *(c[1] for c in cols)]
    heads += ["headroom closed"] if ref else []
    lines = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    for row in rows:
        tag = "seeds" if row["interval"] == ACROSS_SEEDS else "episodes"
        cells = [row["policy"], str(row["episodes"]), str(row["seeds"]), tag]
        cells += [estimate_cell(row[m], row[f"{m}_lo"], row[f"{m}_hi"], k) for m, _, k in cols]
        if ref:
            cells.append(
                estimate_cell(row[HEADROOM], row[f"{HEADROOM}_lo"], row[f"{HEADROOM}_hi"], 1.0)
            )
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _metadata(meta: dict[str, Any]) -> list[str]:
    split = meta.get("split")
    seeds = meta["seeds"]
    return [
        f"- env id: `{meta['env_id']}`",
        f"- env kwargs: `{meta['env_kwargs']}`" + ("" if meta["env_kwargs"] else " (defaults)"),
        f"- evaluation seeds: {seeds_text(seeds)} ({len(seeds)} episodes per run folder and "
        "per scripted baseline)",
        f"- split: `{split}`" if split else "- split: none (this env id has no layout split)",
        *(
            [f"- layouts (scenario-bank index of episode 1, 2, …): {meta['layouts']}"]
            if meta.get("layouts")
            else []
        ),
        f"- backend: `{meta['backend']}`",
        f"- command: `{meta.get('command') or 'not recorded'}`",
    ]


def markdown(
    policies: Sequence[PolicyRuns], meta: dict[str, Any], metrics: Sequence[str] | None = None
) -> str:
    """``results.md``: what was evaluated how, the table with intervals, the per-run rows.

    ``meta``: ``env_id``, ``env_kwargs``, ``seeds`` (evaluation), ``split``, ``backend``,
    ``command``.
    """
    metrics = meta.get("metrics") if metrics is None else metrics
    cols = [c for c in TABLE_COLUMNS if metrics is None or c[0] in metrics]
    pct = f"{100 * CONFIDENCE:.0f} %"
    lines = [f"# Evaluation on {meta['env_id']}", "", *_metadata(meta), ""]
    lines += [results_table(policies, metrics)]
    lines += [
        f"Each cell is `estimate [{pct} CI]`. Interval `seeds`: the interquartile mean (IQM) "
        f"across training seeds of each seed's mean over its episodes, with a {pct} "
        f"stratified-bootstrap interval across seeds ({REPS} replicates). Interval `episodes`: "
        f"the mean over the evaluation episodes with a {pct} bootstrap interval over episodes "
        "(a scripted baseline is deterministic given the episode seed; a learned policy with "
        "one training seed says nothing about the spread over training seeds).",
    ]
    ref = headroom(policies)
    if ref:
        best, best_v, oracle_v = ref
        lines += [
            "",
            "Headroom closed = (best scripted − policy) / (best scripted − oracle) on RMS error: "
            f"best scripted `{best}` ({1e3 * best_v:.3g} mm), `oracle` ({1e3 * oracle_v:.3g} mm); "
            "1 = the oracle's error, 0 = no better than the best scripted, < 0 = worse (the "
            "interval maps the policy's RMS-error interval; the two references are fixed).",
        ]
    heads = ["policy", "run", "training seed", *(c[1] for c in cols)]
    lines += ["", "## Per run", "", "| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    for p in policies:
        for run, res, seed in zip(p.runs, p.results, _seeds(p), strict=True):
            cells = [p.label, run, "" if seed is None else str(seed)]
            cells += [estimate_cell(res.mean(m), math.nan, math.nan, k) for m, _, k in cols]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _seeds(p: PolicyRuns) -> tuple[int | None, ...]:
    return p.training_seeds or (None,) * len(p.results)


def _write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    with naming_file(path), open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def write_reports(out: Path, policies: Sequence[PolicyRuns], meta: dict[str, Any]) -> None:
    """``results.csv`` (per policy), ``seeds.csv`` (per run), ``episodes.csv`` (per episode),
    ``results.md`` (:func:`markdown`) into ``out``; the wall-clock :data:`TIMINGS` go to
    ``compute.csv`` (per episode) instead, so that the other files repeat exactly."""
    out = Path(out)
    metrics = [m for m in METRICS if m not in TIMINGS]
    rows = summary_rows(policies)
    _write_csv(out / "results.csv", [_drop(r, TIMINGS) for r in rows])
    seeds, episodes, compute = [], [], []
    for p in policies:
        for run, res, seed in zip(p.runs, p.results, _seeds(p), strict=True):
            head = {"policy": p.label, "run": run, "training_seed": seed}
            seeds.append(
                {**head, "episodes": len(res.episodes)} | {m: res.mean(m) for m in metrics}
            )
            for e in res.episodes:
                row = {**head, **asdict(e)}
                episodes.append({k: v for k, v in row.items() if k not in TIMINGS})
                compute.append({**head, "seed": e.seed} | {k: row[k] for k in TIMINGS})
    _write_csv(out / "seeds.csv", seeds)
    _write_csv(out / "episodes.csv", episodes)
    _write_csv(out / "compute.csv", compute)
    with naming_file(out / "results.md"):
        (out / "results.md").write_text(markdown(policies, meta))


def _drop(row: dict[str, Any], metrics: Sequence[str]) -> dict[str, Any]:
    gone = {f"{m}{s}" for m in metrics for s in ("", "_lo", "_hi")}
    return {k: v for k, v in row.items() if k not in gone}

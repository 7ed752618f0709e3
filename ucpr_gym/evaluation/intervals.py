"""Interval estimates for learned and scripted results: the interquartile mean (IQM) and 95 %
stratified-bootstrap confidence intervals (Agarwal et al. 2021, "Deep RL at the edge of the
statistical precipice"), with the definitions of the ``rliable`` library.

- IQM: the 25 % trimmed mean of all scores (``rliable.metrics.aggregate_iqm`` is
  ``scipy.stats.trim_mean(scores, 0.25, axis=None)``); with 5 seeds it is the mean of the middle 3.
- Stratified bootstrap: ``scores`` is ``(n_runs, n_tasks)``; each replicate resamples the runs
  with replacement *within each task* (every task keeps its ``n_runs`` scores), as
  ``rliable.library.StratifiedBootstrap``; the interval is the percentile interval of the
  statistic over the replicates (``rliable.library.get_interval_estimates``' default method).

rliable 1.2's own bootstrap is not used: it needs ``arch < 8``, which does not import with
pandas 3, and ``arch >= 8`` no longer takes the ``random_state`` argument rliable passes. This
module keeps its definitions in numpy, with a seeded generator (reproducible intervals).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.stats import trim_mean

__all__ = [
    "BOOTSTRAP_CHUNK_ELEMENTS",
    "CONFIDENCE",
    "REPS",
    "iqm",
    "iqm_ci",
    "mean_ci",
    "stratified_bootstrap_ci",
]

#: Coverage of every interval.
CONFIDENCE = 0.95
#: Bootstrap replicates (the interval's Monte-Carlo error is ~1 % of its width at 2000).
REPS = 2000
#: Resampled scores drawn at a time: replicates are drawn and reduced in chunks of at most
#: this many scores (16 B each: the index and the score), ~32 MB whatever ``reps × n``.
#: Drawing ``k`` replicates and then the next ``m`` consumes the generator exactly as drawing
#: ``k + m`` at once, so the interval does not depend on the chunk size.
BOOTSTRAP_CHUNK_ELEMENTS = 1 << 21


def iqm(scores: np.ndarray, axis: int | None = None) -> np.ndarray | float:
    """Interquartile mean: the mean of the scores between the 25th and 75th percentile
    (trimmed mean cutting ``int(0.25 n)`` scores off each end; ``axis=None``: all scores)."""
    return trim_mean(np.asarray(scores, dtype=float), 0.25, axis=axis)


def _as_runs_by_tasks(scores: np.ndarray) -> np.ndarray:
    a = np.asarray(scores, dtype=float)
    a = a[:, None] if a.ndim == 1 else a
    if a.ndim != 2 or a.shape[0] < 1 or a.shape[1] < 1:
        raise ValueError(f"scores must be (n_runs,) or (n_runs, n_tasks), got shape {a.shape}")
    return a


def stratified_bootstrap_ci(
    scores: np.ndarray,
    statistic: Callable[[np.ndarray], np.ndarray] | None = None,
    reps: int = REPS,
    confidence: float = CONFIDENCE,
    seed: int = 0,
) -> tuple[float, float]:
    """Percentile bootstrap interval of ``statistic`` over runs resampled within each task.

    Args:
        scores: ``(n_runs,)`` (one task) or ``(n_runs, n_tasks)``.
        statistic: maps a ``(k, n_runs * n_tasks)`` batch of resampled scores to ``(k,)``, one
            value per row (default: the IQM of each replicate); it is called on chunks of
            replicates (:data:`BOOTSTRAP_CHUNK_ELEMENTS`), so memory stays bounded.
        reps: bootstrap replicates (> 0).
        confidence: coverage in (0, 1).
        seed: seed of the generator that draws the resamples.

    Returns:
        ``(lower, upper)``. A single run gives the degenerate interval at its score.
    """
    a = _as_runs_by_tasks(scores)
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    if reps < 1:
        raise ValueError(f"reps must be > 0, got {reps}")
    stat = statistic or (lambda batch: iqm(batch, axis=1))
    n_runs, n_tasks = a.shape
    rng = np.random.default_rng(seed)
    per_chunk = max(1, BOOTSTRAP_CHUNK_ELEMENTS // (n_runs * n_tasks))
    values = np.empty(reps)
    for start in range(0, reps, per_chunk):
        k = min(per_chunk, reps - start)
        rows = rng.integers(0, n_runs, size=(k, n_runs, n_tasks))
        resampled = a[rows, np.arange(n_tasks)].reshape(k, n_runs * n_tasks)
        del rows
        with np.errstate(invalid="ignore"):  # inf − inf of a metric that is inf in some runs
            values[start : start + k] = np.asarray(stat(resampled), dtype=float)
    alpha = 100.0 * (1.0 - confidence) / 2.0
    if not np.all(np.isfinite(values)):
        lo = hi = float(np.mean(values)) if np.all(values == values[0]) else float("nan")
        return lo, hi
    lo, hi = np.percentile(values, [alpha, 100.0 - alpha])
    return float(lo), float(hi)


def iqm_ci(
    per_seed_values: np.ndarray, reps: int = REPS, confidence: float = CONFIDENCE, seed: int = 0
) -> tuple[float, float, float]:
    """``(iqm, lower, upper)`` of per-seed scores ``(n_seeds,)`` or ``(n_seeds, n_tasks)``:
    the IQM over all of them and its stratified-bootstrap interval across seeds."""
    a = _as_runs_by_tasks(per_seed_values)
    lo, hi = stratified_bootstrap_ci(a, reps=reps, confidence=confidence, seed=seed)
    return float(iqm(a)), lo, hi


def mean_ci(
    values: np.ndarray, reps: int = REPS, confidence: float = CONFIDENCE, seed: int = 0
) -> tuple[float, float, float]:
    """``(mean, lower, upper)``: the mean of ``values`` (e.g. one policy's evaluation episodes)
    and its percentile-bootstrap interval over them (for a deterministic scripted baseline or
    a single training seed, whose only spread is over evaluation episodes)."""
    a = _as_runs_by_tasks(values)
    lo, hi = stratified_bootstrap_ci(
        a, lambda batch: np.mean(batch, axis=1), reps=reps, confidence=confidence, seed=seed
    )
    with np.errstate(invalid="ignore"):
        return float(np.mean(a)), lo, hi

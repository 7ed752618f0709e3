"""IQM and stratified-bootstrap intervals against hand-computed values and scipy's bootstrap
(rliable's definitions)."""

from __future__ import annotations

import numpy as np
import pytest

from ucpr_gym.evaluation.intervals import iqm, iqm_ci, mean_ci, stratified_bootstrap_ci


@pytest.mark.parametrize(
    ("scores", "expected"),
    [
        ([1, 2, 3, 4, 100], 3.0),  # 5 seeds: the middle 3 (2, 3, 4)
        ([1, 2, 3, 10], 2.5),  # 4: the middle 2
        ([0, 0, 0, 0, 5, 5, 5, 5], 2.5),  # 8: cut 2 each end → 0, 0, 5, 5
        ([[1, 2], [3, 4], [5, 6], [7, 8]], 4.5),  # all 8 scores of 2 tasks: 3, 4, 5, 6
        ([7.0, 1.0], 4.0),  # 2 seeds: nothing trimmed, the mean
        ([3.0], 3.0),
    ],
)
def test_iqm_of_known_arrays(scores, expected):
    assert iqm(scores) == pytest.approx(expected)
    assert iqm_ci(scores)[0] == pytest.approx(expected)


def test_iqm_and_its_stratified_interval_match_scipy():
    """rliable's IQM is ``trim_mean(scores, 0.25, axis=None)``; its stratified bootstrap
    resamples each task's runs on their own, which is scipy's bootstrap of one sample per task
    (``paired=False``) with the IQM of their union as the statistic."""
    from scipy.stats import bootstrap, trim_mean

    scores = np.random.default_rng(2).normal(size=(12, 3)) * [1, 2, 5] + [0, 1, 3]
    point, lo, hi = iqm_ci(scores, reps=20_000)
    assert point == pytest.approx(trim_mean(scores.reshape(-1), 0.25))

    def union_iqm(*samples, axis=-1):
        return trim_mean(np.concatenate(samples, axis=axis), 0.25, axis=axis)

    ref = bootstrap(
        tuple(scores.T), union_iqm, method="percentile", n_resamples=20_000, random_state=0
    ).confidence_interval
    # measured: +0.0022 / -0.0220 (interval width 1.53; scipy's own seed-to-seed spread of the
    # upper end is 0.007); pooling the tasks instead is off by 0.15 / 0.39
    assert lo == pytest.approx(ref.low, abs=0.05)
    assert hi == pytest.approx(ref.high, abs=0.05)


def test_two_runs_interval_by_hand():
    # resamples of (0, 1): 0 (p 1/4), 0.5 (1/2), 1 (1/4) → the 2.5 / 97.5 percentiles are 0, 1
    assert stratified_bootstrap_ci([0.0, 1.0]) == (0.0, 1.0)
    assert iqm_ci([0.0, 1.0]) == (0.5, 0.0, 1.0)
    assert iqm_ci([2.0, 2.0, 2.0]) == (2.0, 2.0, 2.0)  # no spread, no interval


def test_ci_contains_the_iqm_and_shrinks_with_more_seeds():
    from scipy.stats import norm

    widths = []
    for n in (5, 20, 80):  # seeds spread like N(1, 0.2²): its quantiles at (k + 1/2) / n
        point, lo, hi = iqm_ci(1.0 + 0.2 * norm.ppf((np.arange(n) + 0.5) / n))
        assert lo < point < hi
        widths.append(hi - lo)
    assert widths[0] > widths[1] > widths[2]
    # ~1/sqrt(n): 4x the seeds about halves the width
    assert 0.3 < widths[2] / widths[1] < 0.75


def test_stratified_over_tasks():
    # two tasks of different scale, no spread within a task: every stratified resample keeps
    # five 0s and five 10s, so the IQM (of 0,0,0,10,10,10) is always 5 ...
    scores = np.array([[0.0, 10.0]] * 5)
    assert iqm_ci(scores) == (5.0, 5.0, 5.0)
    # ... while pooling the ten scores as one task resamples the mixture
    lo, hi = stratified_bootstrap_ci(scores.reshape(-1))
    assert lo < 5.0 < hi


def test_seeded_and_reproducible():
    x = np.random.default_rng(1).normal(size=6)
    assert iqm_ci(x, seed=4) == iqm_ci(x, seed=4)
    assert iqm_ci(x, seed=4)[1:] != iqm_ci(x, seed=5)[1:]


def test_mean_ci_matches_scipy_percentile_bootstrap():
    from scipy.stats import bootstrap

    x = np.random.default_rng(1).normal(size=20)
    mean, lo, hi = mean_ci(x, reps=20_000)
    ref = bootstrap((x,), np.mean, method="percentile", n_resamples=20_000, random_state=0)
    assert mean == pytest.approx(x.mean())
    # measured: -0.0003 / -0.0007 (interval width 0.51, scipy's seed-to-seed spread 0.002)
    assert lo == pytest.approx(ref.confidence_interval.low, abs=0.003)
    assert hi == pytest.approx(ref.confidence_interval.high, abs=0.003)


def test_metrics_that_are_not_finite():
    assert iqm_ci([np.inf] * 5) == (np.inf, np.inf, np.inf)  # e.g. clearance with no obstacle
    point, lo, hi = mean_ci([1.0, np.inf])
    assert point == np.inf and np.isnan(lo) and np.isnan(hi)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"scores": np.zeros((2, 2, 2))}, "shape"),
        ({"scores": []}, "shape"),
        ({"scores": [1.0], "confidence": 1.0}, "confidence"),
        ({"scores": [1.0], "reps": 0}, "reps"),
    ],
)
def test_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        stratified_bootstrap_ci(**kwargs)

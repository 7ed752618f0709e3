"""Paired comparisons (``ucpr compare``): the differences per episode, their intervals, the
IQM across runs, and the refusals."""

from __future__ import annotations

import csv

import numpy as np

from ucpr_gym.cli import main
from ucpr_gym.evaluation.intervals import iqm, mean_ci
from ucpr_gym.evaluation.paired import metric_scale, paired_runs, paired_table

FIELDS = ["policy", "run", "training_seed", "seed", "rms_error_m", "success"]


def _write(path, rows):
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=FIELDS)
        writer.writeheader()
        writer.writerows(rows)
    return path


def _episodes(ref, runs, seeds):
    """Rows of a scripted reference (values ``ref``) and of one learned policy with one run per
    entry of ``runs`` (each a list of values, one per seed)."""
    rows = [
        {"policy": "ref", "run": "", "seed": s, "rms_error_m": v, "success": v < 2e-4}
        for s, v in zip(seeds, ref, strict=True)
    ]
    for k, values in enumerate(runs):
        rows += [
            {
                "policy": "learned",
                "run": f"runs/r{k}",
                "training_seed": k,
                "seed": s,
                "rms_error_m": v,
                "success": v < 2e-4,
            }
            for s, v in zip(seeds, values, strict=True)
        ]
    return rows


def test_differences_per_episode_and_iqm_across_runs(tmp_path):
    rng = np.random.default_rng(0)
    seeds = list(range(10000, 10020))
    ref = rng.uniform(1e-4, 3e-4, 20)
    offsets = [-1e-5, -2e-5, -3e-5, -4e-5, 5e-5]
    path = _write(tmp_path / "episodes.csv", _episodes(ref, [ref + d for d in offsets], seeds))
    runs = paired_runs(path, "ref", "rms_error_m")
    assert [r.run for r in runs] == [f"runs/r{k}" for k in range(5)]
    for r, d in zip(runs, offsets, strict=True):
        np.testing.assert_allclose(r.diff, d, atol=1e-12)
        assert (r.below, r.above) == ((20, 0) if d < 0 else (0, 20))
    table = paired_table(path, "ref", "rms_error_m")
    assert "RMS err [mm]: policy − ref, paired over 20 evaluation episodes" in table
    # the IQM of the five means (in mm): the middle three of −0.04 … +0.05
    want = 1e3 * iqm(np.array(offsets))
    assert f"| learned | 5 runs | seeds (IQM) | {want:+.4g} [" in table
    assert "| learned | runs/r0 | episodes | -0.01 [-0.01, -0.01] | 20 | 0 |" in table
    assert "| learned | runs/r4 | episodes | +0.05 [+0.05, +0.05] | 0 | 20 |" in table


def test_pairing_sees_what_separate_intervals_hide(tmp_path):
    """A policy 0.01 mm better on every episode of a widely spread reference: the separate
    intervals overlap, the paired one excludes zero."""
    rng = np.random.default_rng(1)
    seeds = list(range(20))
    ref = rng.uniform(1e-4, 3e-4, 20)
    better = ref - 1e-5 + rng.normal(0, 1e-7, 20)
    path = _write(tmp_path / "episodes.csv", _episodes(ref, [better], seeds))
    _, lo_ref, hi_ref = mean_ci(ref)
    _, lo_b, hi_b = mean_ci(better)
    assert lo_ref < hi_b and lo_b < hi_ref  # the separate intervals overlap
    (run,) = paired_runs(path, "ref", "rms_error_m")
    _, lo, hi = mean_ci(run.diff)
    assert hi < 0 and run.below == 20


def test_success_is_a_rate_difference(tmp_path):
    seeds = [0, 1, 2, 3]
    path = _write(
        tmp_path / "episodes.csv",
        _episodes([1e-4, 1e-4, 3e-4, 1e-4], [[1e-4, 3e-4, 3e-4, 3e-4]], seeds),
    )
    (run,) = paired_runs(path, "ref", "success")
    np.testing.assert_array_equal(run.diff, [0, -1, 0, -1])
    assert metric_scale("success") == ("success rate", 1.0)
    assert metric_scale("min_clearance_m") == ("min clearance [mm]", 1e3)
    assert metric_scale("steps") == ("steps", 1.0)


def test_refusals_are_one_line_and_name_the_problem(tmp_path, capsys):
    seeds = [0, 1, 2]
    good = _write(tmp_path / "episodes.csv", _episodes([1e-4] * 3, [[2e-4] * 3, [1e-4] * 3], seeds))
    rows = _episodes([1e-4] * 3, [[2e-4] * 3], seeds)
    rows[-1]["seed"] = 7
    other_seeds = _write(tmp_path / "other.csv", rows)
    rows = _episodes([1e-4] * 3, [[2e-4] * 3], seeds)
    rows[0]["rms_error_m"] = float("inf")
    infinite = _write(tmp_path / "inf.csv", rows)
    cases = [
        (["compare", str(infinite), "--reference", "ref"], "rms_error_m is inf for ref"),
        (["compare", str(good), "--reference", "nope"], "no policy 'nope'"),
        (["compare", str(good), "--reference", "learned"], "the reference 'learned' has 2 runs"),
        (["compare", str(good), "--reference", "ref", "--metric", "x_m"], "no column 'x_m'"),
        (["compare", str(other_seeds), "--reference", "ref"], "evaluated on other seeds"),
        (["compare", str(tmp_path / "missing.csv"), "--reference", "ref"], "missing.csv"),
    ]
    for argv, message in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip()
        assert "\n" not in err and message in err, (argv, err)
    assert main(["compare", str(good), "--reference", "ref"]) == 0
    out = capsys.readouterr().out
    assert "| learned | 2 runs | seeds (IQM) |" in out

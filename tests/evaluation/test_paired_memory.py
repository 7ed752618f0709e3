"""Bounded memory in ``ucpr compare``: the bootstrap draws its replicates in chunks (the same
draws, so the same intervals, whatever the chunk size) and the CSV is read line by line with
a bound on each line (``/dev/zero`` is refused after 64 k characters, not after the memory)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.cli_checks import peak_traced_bytes
from ucpr_gym.cli import main
from ucpr_gym.evaluation import intervals
from ucpr_gym.evaluation.intervals import iqm_ci, mean_ci, stratified_bootstrap_ci
from ucpr_gym.evaluation.paired import MAX_LINE_CHARS, paired_table


@pytest.mark.parametrize("shape", [(1,), (7,), (5, 3), (333,), (4, 11)])
def test_chunk_size_does_not_change_the_interval(monkeypatch, shape):
    scores = np.random.default_rng(3).normal(size=shape)
    whole = (iqm_ci(scores), mean_ci(scores), stratified_bootstrap_ci(scores, reps=101, seed=9))
    for chunk in (1, 7, 1000):
        monkeypatch.setattr(intervals, "BOOTSTRAP_CHUNK_ELEMENTS", chunk)
        parts = (
            iqm_ci(scores),
            mean_ci(scores),
            stratified_bootstrap_ci(scores, reps=101, seed=9),
        )
        assert parts == whole, chunk


def test_bootstrap_memory_does_not_grow_with_replicates_times_episodes():
    values = np.random.default_rng(0).normal(size=20_000)  # unchunked: 2000 × 20 k × 16 B
    peak = peak_traced_bytes(lambda: mean_ci(values))
    assert peak < 3 * 16 * intervals.BOOTSTRAP_CHUNK_ELEMENTS, peak  # measured ~34 MB


def _read_dev_zero() -> None:
    with pytest.raises(ValueError, match="/dev/zero: a line longer than"):
        paired_table(Path("/dev/zero"), "ref", "x")


def test_a_file_without_line_ends_is_refused_within_one_line(tmp_path, capsys):
    peak = peak_traced_bytes(_read_dev_zero)
    assert peak < 1_000_000, peak  # measured ~0.3 MB
    assert main(["compare", "/dev/zero", "--reference", "ref"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        f"ucpr compare: error: /dev/zero: a line longer than {MAX_LINE_CHARS} characters; "
        "not an episodes.csv"
    )
    long = tmp_path / "episodes.csv"
    long.write_text("policy,seed,x\n" + "a" * (MAX_LINE_CHARS + 5) + ",1,2\n")
    with pytest.raises(ValueError, match="a line longer than"):
        paired_table(long, "a", "x")

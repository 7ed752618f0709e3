"""Bounded memory: CSV output is streamed in chunks (flat peak whatever the length) and a sample
grid that cannot fit is refused before anything is allocated, naming the count, the bytes and a
``dt`` that fits."""

from __future__ import annotations

import csv
import io
import os
import re
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from ucpr_gym import checks
from ucpr_gym.checks import MAX_SAMPLES, check_sample_count
from ucpr_gym.cli import main
from ucpr_gym.csv_stream import row_slices, write_csv_chunks
from ucpr_gym.planning.paths.reference import Reference
from ucpr_gym.planning.paths.segments import paper_path
from ucpr_gym.planning.paths.table import PLAN_COLUMNS, PlanTable, write_csv


@pytest.fixture(autouse=True)
def _plenty_of_memory(monkeypatch):
    """The fixed cap, not this machine's free memory, decides here (tests that need the
    memory term patch it themselves)."""
    monkeypatch.setattr(checks, "available_memory_bytes", lambda: 1 << 50)


def _table(n: int, seed: int = 0) -> PlanTable:
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 1e-3
    return PlanTable(t, *(rng.normal(scale=100.0, size=(n, 3)) for _ in range(5)))


def _old_write_csv(table: PlanTable, units: str) -> bytes:
    """The writer before streaming: every value formatted into Python lists at once."""
    buf = io.StringIO(newline="")
    writer = csv.writer(buf)
    writer.writerow(PLAN_COLUMNS)
    writer.writerows(np.char.mod("%.9g", table.as_array(units)).tolist())
    return buf.getvalue().encode()


@pytest.mark.parametrize("units", ["m", "mm"])
def test_streamed_csv_equals_the_unstreamed_bytes(tmp_path, units):
    table = _table(20_000)  # several chunks and a partial last one
    out = tmp_path / "t.csv"
    write_csv(out, table, units)
    assert out.read_bytes() == _old_write_csv(table, units)


def test_chunk_size_does_not_change_the_output(tmp_path):
    data = np.random.default_rng(1).normal(size=(1001, 3))
    outs = []
    for k, chunk in enumerate((1, 7, 1000, 5000)):
        out = tmp_path / f"{k}.csv"
        write_csv_chunks(out, ("a", "b", "c"), len(data), lambda s: data[s], chunk_rows=chunk)
        outs.append(out.read_bytes())
    assert len(set(outs)) == 1
    assert outs[0].count(b"\n") == 1002
    assert [(s.start, s.stop) for s in row_slices(5, 2)] == [(0, 2), (2, 4), (4, 5)]


_RSS_SCRIPT = """
import resource, sys
import numpy as np
from ucpr_gym.planning.paths.table import PlanTable, write_csv
n = 200_000
rng = np.random.default_rng(0)
table = PlanTable(np.arange(n) * 1e-3, *(rng.normal(size=(n, 3)) for _ in range(5)))
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
write_csv(sys.argv[1], table, "m")
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before)
"""


def test_csv_writer_memory_is_flat(tmp_path):
    # 200,000 rows: 26 MB of values, ~30 MB of text; formatted at once they took ~0.6 GB
    out = tmp_path / "big.csv"
    res = subprocess.run(
        [sys.executable, "-c", _RSS_SCRIPT, str(out)],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])},
        check=True,
        timeout=120,
    )
    growth_kb = int(res.stdout.strip())
    assert growth_kb < 30_000, growth_kb  # ru_maxrss is in kB on Linux
    assert out.read_text().count("\n") == 200_001


def test_sample_bound_message_and_a_dt_that_fits():
    with pytest.raises(ValueError) as exc:
        check_sample_count(80.0, 1e-6)
    msg = str(exc.value)
    assert "80,000,002 samples" in msg and "GB" in msg and f"{MAX_SAMPLES:,}" in msg
    fit = float(msg.rsplit("dt >= ", 1)[1].split()[0])
    assert check_sample_count(80.0, fit) <= MAX_SAMPLES  # the suggested dt does fit
    assert check_sample_count(80.0, 0.01) == 8002


def test_sample_bound_follows_available_memory(monkeypatch):
    monkeypatch.setattr(checks, "available_memory_bytes", lambda: 2_000_000)  # 2 MB
    assert check_sample_count(9.0, 1.0, bytes_per_sample=1000) == 11
    with pytest.raises(ValueError, match="the limit is 1,000 samples"):
        check_sample_count(80.0, 0.01, bytes_per_sample=1000)
    monkeypatch.setattr(checks, "available_memory_bytes", lambda: None)
    assert check_sample_count(80.0, 1e-5) == 8_000_002


def test_reference_times_refuses_before_allocating():
    ref = Reference(paper_path(), "quintic", 1.0)
    tracemalloc.start()
    try:
        t0 = time.process_time()
        with pytest.raises(ValueError, match="use dt >= "):
            ref.times(1e-6)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert time.process_time() - t0 < 0.5 and peak < 1e6


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--dt", "1e-6"], "80,000,002 samples"),
        (["--speed", "1e-6"], "use dt >= 8.01 s"),
        (["--speed", "1e300"], r"expected a finite number in \[1e-12, 1e\+12\]"),
        (["--dt", "1e-300"], r"expected a finite number in \[1e-12, 1e\+12\]"),
    ],
)
def test_plan_refuses_grids_that_cannot_fit(tmp_path, capsys, argv, match):
    out = tmp_path / "o.csv"
    t0 = time.process_time()
    try:
        code = main(["plan", "--method", "quintic", *argv, "--out", str(out)])
    except SystemExit as exc:  # argparse errors
        code = exc.code
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err and "Traceback" not in err, err
    assert time.process_time() - t0 < 5.0
    assert re.search(match, err), err
    assert not list(tmp_path.iterdir())

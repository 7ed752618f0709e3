"""Numeric tables written to CSV in fixed-size chunks of rows, so memory stays flat.

Formatting a whole table at once (``np.char.mod`` + ``tolist``) holds every value as a Python
string: ~2.5 GB for an 800,000-row, 16-column table. Here only ``CHUNK_ROWS`` rows are formatted
at a time (a few MB), whatever the length of the table.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import numpy as np

__all__ = ["CHUNK_ROWS", "row_slices", "write_csv_chunks"]

CHUNK_ROWS = 16384


def row_slices(n_rows: int, chunk_rows: int = CHUNK_ROWS) -> Iterator[slice]:
    """Consecutive slices of at most ``chunk_rows`` rows covering ``range(n_rows)``."""
    if chunk_rows < 1:
        raise ValueError(f"chunk_rows must be >= 1, got {chunk_rows!r}")
    for start in range(0, n_rows, chunk_rows):
        yield slice(start, min(start + chunk_rows, n_rows))


def write_csv_chunks(
    path: str | Path,
    header: Sequence[str],
    n_rows: int,
    rows: Callable[[slice], np.ndarray],
    fmt: str = "%.9g",
    newline: str = "\n",
    chunk_rows: int = CHUNK_ROWS,
) -> None:
    """Write a header line and ``n_rows`` numeric rows, formatting one chunk at a time.

    Args:
        path: destination (opened with ``"w"``; use an atomic temporary path for files).
        header: column names, written comma-separated.
        n_rows: number of data rows.
        rows: ``rows(slice)`` returns those rows as a 2-D array of ``len(header)`` columns.
        fmt: printf-style format of one value.
        newline: line terminator (``"\\r\\n"`` reproduces ``csv.writer``'s default).
        chunk_rows: rows formatted per chunk.
    """
    ncol = len(header)
    line = ",".join([fmt] * ncol) + newline
    with open(path, "w", newline="", encoding="utf-8") as fh:
        fh.write(",".join(header) + newline)
        for s in row_slices(n_rows, chunk_rows):
            block = np.asarray(rows(s), dtype=float)
            if block.ndim != 2 or block.shape[1] != ncol:
                raise ValueError(f"rows({s}) must have shape (n, {ncol}), got {block.shape}")
            fh.write((line * block.shape[0]) % tuple(block.ravel().tolist()))

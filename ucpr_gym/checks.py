"""Small argument checks shared across the package (errors name the bad value)."""

from __future__ import annotations

import math
import os

import numpy as np

__all__ = [
    "MAX_SAMPLES",
    "SAMPLE_BYTES",
    "available_memory_bytes",
    "check_memory_count",
    "check_positive",
    "check_sample_count",
    "check_times",
]

# Bound on a sample grid (every planned or simulated trajectory is sampled on one): at most
# MAX_SAMPLES samples and at most MEMORY_FRACTION of the available memory at SAMPLE_BYTES per
# sample. SAMPLE_BYTES covers the ~0.7 kB per sample that planning a table (positions,
# velocities, accelerations, jerks, cable lengths, inverse dynamics) needs at its peak.
MAX_SAMPLES = 10_000_000
SAMPLE_BYTES = 1024
MEMORY_FRACTION = 0.5


def check_positive(name: str, value: object) -> float:
    """``value`` as a float if it is a finite real number > 0, else ValueError naming it."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if not ok or not math.isfinite(float(value)) or float(value) <= 0:  # type: ignore[arg-type]
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)  # type: ignore[arg-type]


def check_times(t_s: np.ndarray, duration_s: float) -> None:
    """Sample times must be finite and inside [0, duration_s] (tolerance 1e-9 relative)."""
    if not np.all(np.isfinite(t_s)):
        raise ValueError("sample times must be finite")
    tol = 1e-9 * max(1.0, duration_s)
    if t_s.size and (t_s.min() < -tol or t_s.max() > duration_s + tol):
        bad = t_s[(t_s < -tol) | (t_s > duration_s + tol)][0]
        raise ValueError(f"sample time {float(bad)!r} s outside [0, {duration_s}] s")


def available_memory_bytes() -> int | None:
    """Memory available to new allocations (Linux ``MemAvailable``), or None if unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, AttributeError):
        return None


def _bytes(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if n < 1000 or unit == "TB":
            return f"{n:.3g} {unit}"
        n /= 1000
    return f"{n:.3g} TB"  # pragma: no cover


def check_memory_count(name: str, n: int, bytes_each: int) -> int:
    """``n`` if ``n`` items of ``bytes_each`` (measured) fit in MEMORY_FRACTION of the available
    memory (no bound when it is unknown), else ValueError naming ``name``, the bytes needed and
    the largest ``n`` that fits; checked before any allocation."""
    avail = available_memory_bytes()
    if avail is None:
        return n
    limit = max(1, int(avail * MEMORY_FRACTION) // bytes_each)
    if n > limit:
        raise ValueError(
            f"{name}={n:,} needs ~{_bytes(n * bytes_each)} (~{_bytes(bytes_each)} each); the "
            f"limit here is {name} <= {limit:,} ({MEMORY_FRACTION:g} of the available memory, "
            f"{_bytes(avail)})"
        )
    return n


def check_sample_count(duration_s: float, dt_s: float, bytes_per_sample: int = SAMPLE_BYTES) -> int:
    """Upper bound on the samples of the grid 0, dt, 2 dt, ..., duration; checked before any
    allocation.

    Raises:
        ValueError: more than MAX_SAMPLES samples, or more than MEMORY_FRACTION of the
            available memory at ``bytes_per_sample``; the message gives the sample count, the
            bytes and the smallest ``dt`` that fits.
    """
    duration_s = float(duration_s)
    dt_s = check_positive("dt", dt_s)
    limit = MAX_SAMPLES
    avail = available_memory_bytes()
    if avail is not None:
        limit = max(2, min(limit, int(avail * MEMORY_FRACTION) // bytes_per_sample))
    ratio = duration_s / dt_s
    # floor(ratio) + 1 grid points, plus the end point (as Reference.times counts them)
    n = math.floor(ratio + 1e-9) + 2 if ratio < 1e300 else math.inf
    if n <= limit:
        return int(n)
    fit = duration_s / max(limit - 2, 1)
    scale = 10.0 ** (math.floor(math.log10(fit)) - 2)
    fit = math.ceil(fit / scale) * scale  # 3 significant digits, rounded up so that it fits
    count = f"{n:,.0f}" if math.isfinite(n) else "infinitely many"
    raise ValueError(
        f"sampling {duration_s:g} s every dt = {dt_s:g} s needs {count} samples "
        f"(~{_bytes(n * bytes_per_sample)}); the limit is {limit:,} samples ({MAX_SAMPLES:,} "
        f"or {MEMORY_FRACTION:g} of the available memory at ~{bytes_per_sample} B each): "
        f"use dt >= {fit:.3g} s"
    )

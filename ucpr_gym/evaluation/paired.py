"""Paired comparisons on the same evaluation episodes (``ucpr compare``).

``agents.evaluate`` runs every policy on the same evaluation seeds, so episode ``s`` of two
policies shares its domain draw (and, on ``UCPR-Masts-v1``, its layout). The difference of a
metric per episode, policy minus reference, removes the spread the episodes share, which the
two separate intervals of ``results.md`` keep: two intervals can overlap while one policy is
better on nearly every episode, or the reverse.

From an evaluation's ``episodes.csv``, per run folder (training seed) of every other policy:

- the mean over the shared episodes of (run − reference), with its 95 % percentile-bootstrap
  interval over episodes (:func:`~ucpr_gym.evaluation.intervals.mean_ci`), and on how many
  episodes the run is below and above the reference;
- per policy with several runs: the IQM across runs of those means, with its 95 %
  stratified-bootstrap interval across runs (:func:`~ucpr_gym.evaluation.intervals.iqm_ci`),
  the same statistic as ``results.md``'s ``seeds`` rows.

The reference is a policy with one run (a scripted baseline, or one training seed); every
run compared with it must have been evaluated on exactly its seeds.
"""

from __future__ import annotations

import csv
from collections import defaultdict
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import numpy as np

from ucpr_gym.config_io import truncate
from ucpr_gym.evaluation.intervals import iqm_ci, mean_ci
from ucpr_gym.evaluation.model_card import CARD_METRICS, MASTS_CARD_METRICS

__all__ = ["MAX_LINE_CHARS", "PairedRun", "metric_scale", "paired_runs", "paired_table"]

#: Longest line of an ``episodes.csv`` read (an evaluation's lines are ~300 characters): the file
#: is read line by line, each line bounded, so a file with no line ends (``/dev/zero``) is
#: refused after reading this much instead of filling the memory.
MAX_LINE_CHARS = 64 * 1024


@dataclass(frozen=True)
class PairedRun:
    """One run's differences to the reference on the shared episodes (metric's units)."""

    policy: str
    run: str
    diff: np.ndarray  # per evaluation seed, in seed order

    @property
    def below(self) -> int:
        return int(np.sum(self.diff < 0))

    @property
    def above(self) -> int:
        return int(np.sum(self.diff > 0))


def metric_scale(column: str) -> tuple[str, float]:
    """The label and scale the model cards use for an ``episodes.csv`` column (metres shown
    in mm); an unknown column keeps its name and unit."""
    for col, label, scale in (*CARD_METRICS, *MASTS_CARD_METRICS):
        if col == column:
            return label, scale
    return column, 1.0


def _value(text: str, where: str) -> float:
    if text is None:  # a row shorter than the header (csv.DictReader fills in None)
        raise ValueError(f"{where}: fewer fields than the header")
    if text in ("True", "False"):
        return float(text == "True")
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"{where}: not a number: {text!r}") from None


def _seed(text: str, where: str) -> int:
    """An evaluation seed: a plain integer (``10000.7``, ``nan`` or ``inf`` are refused, not
    truncated)."""
    if text is None:
        raise ValueError(f"{where}: fewer fields than the header")
    try:
        return int(text.strip())
    except ValueError:
        raise ValueError(f"{where}: seed must be an integer, got {truncate(text, 40)!r}") from None


def _lines(fh: TextIO, path: Path) -> Iterator[str]:
    """The lines of ``fh``, each read with a bound (:data:`MAX_LINE_CHARS`)."""
    while line := fh.readline(MAX_LINE_CHARS + 1):
        if len(line) > MAX_LINE_CHARS:
            raise ValueError(
                f"{path}: a line longer than {MAX_LINE_CHARS} characters; not an episodes.csv"
            )
        yield line


def _episodes(path: Path, column: str) -> dict[str, dict[str, dict[int, float]]]:
    """policy -> run -> {evaluation seed: value of ``column``}, read line by line."""
    with open(path, newline="") as fh:
        reader = csv.DictReader(_lines(fh, path))
        fields = reader.fieldnames or []
        for need in ("policy", "seed", column):
            if need not in fields:
                raise ValueError(f"{path}: no column {need!r} (columns: {', '.join(fields)})")
        out: dict[str, dict[str, dict[int, float]]] = defaultdict(lambda: defaultdict(dict))
        try:
            for row in reader:
                where = f"{path}:{reader.line_num}"
                if None in row:
                    raise ValueError(f"{where}: more fields than the header")
                run = row.get("run") or row["policy"]
                value = _value(row[column], where)
                if not np.isfinite(value):
                    raise ValueError(
                        f"{where}: {column} is {value} for {truncate(row['policy'], 40)}; the "
                        "metric is not finite here (e.g. a clearance on an env without obstacles)"
                    )
                out[row["policy"]][run][_seed(row["seed"], where)] = value
        except csv.Error as err:  # e.g. a field over csv.field_size_limit()
            at = f"{path}:{reader.line_num + 1}"  # the record being read starts after line_num
            raise ValueError(f"{at}: not an episodes.csv ({err})") from None
    if not out:
        raise ValueError(f"{path}: no episodes")
    return out


def paired_runs(path: Path, reference: str, column: str) -> list[PairedRun]:
    """Every run's per-episode difference to ``reference`` in ``column`` (raw units)."""
    data = _episodes(Path(path), column)
    if reference not in data:
        raise ValueError(f"no policy {reference!r} in {path}; policies: {', '.join(sorted(data))}")
    if len(data[reference]) != 1:
        raise ValueError(
            f"the reference {reference!r} has {len(data[reference])} runs; name a policy "
            "with one (a scripted baseline, or one training seed's label)"
        )
    ref = next(iter(data[reference].values()))
    seeds = sorted(ref)
    out = []
    for policy, runs in data.items():
        if policy == reference:
            continue
        for run, values in runs.items():
            if sorted(values) != seeds:
                raise ValueError(
                    f"{policy} ({run}) was evaluated on other seeds than {reference}: "
                    "compare runs of one evaluation"
                )
            diff = np.array([values[s] - ref[s] for s in seeds])
            out.append(PairedRun(policy, run, diff))
    if not out:
        raise ValueError(f"{path}: no policy besides the reference {reference!r}")
    return out


def _text(label: str) -> str:
    """A policy or run label as one markdown table cell: ``|`` escaped, a line break or other
    control character shown as its escape (``\\n``), so that no label breaks the table."""
    out = label.replace("\\", "\\\\").replace("|", "\\|")
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode() for c in out)


def _cell(est: float, lo: float, hi: float, scale: float) -> str:
    return f"{scale * est:+.4g} [{scale * lo:+.4g}, {scale * hi:+.4g}]"


def paired_table(path: Path, reference: str, column: str) -> str:
    """Markdown: per run and (for policies with several runs) per policy, the paired
    difference to ``reference`` with its interval (see the module docstring)."""
    runs = paired_runs(path, reference, column)
    label, scale = metric_scale(column)
    n = len(runs[0].diff)
    lines = [
        f"{label}: policy − {_text(reference)}, paired over {n} evaluation episodes "
        "(the same seeds)",
        "",
        "| policy | run | interval | difference [95 % CI] | episodes below | episodes above |",
        "|---|---|---|---|---|---|",
    ]
    by_policy: dict[str, list[PairedRun]] = defaultdict(list)
    for r in runs:
        by_policy[r.policy].append(r)
    for policy, group in by_policy.items():
        if len(group) > 1:
            means = np.array([r.diff.mean() for r in group])
            below = sum(r.below for r in group) / len(group)
            above = sum(r.above for r in group) / len(group)
            cell = _cell(*iqm_ci(means), scale)
            lines.append(
                f"| {_text(policy)} | {len(group)} runs | seeds (IQM) | {cell} "
                f"| {below:.3g} per run | {above:.3g} per run |"
            )
        for r in group:
            lines.append(
                f"| {_text(policy)} | {_text(r.run)} | episodes | {_cell(*mean_ci(r.diff), scale)} "
                f"| {r.below} | {r.above} |"
            )
    return "\n".join(lines) + "\n"

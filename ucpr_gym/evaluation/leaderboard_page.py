"""The leaderboard page (``docs/results/leaderboard.md``), rendered from the leaderboard files
of :mod:`ucpr_gym.evaluation.leaderboard` (``leaderboard_<env id>.csv`` in the same folder).

:func:`render` states the protocol once (episode seeds, episodes, split, training budget,
statistic), then gives one table per task, its rows sorted by the task's primary metric
(ties share a rank), and the command that made each row. ``python scripts/leaderboard.py``
writes the page; :func:`stale` says whether the page on disk differs from what its data
renders (the check CI runs).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from pathlib import Path

from ucpr_gym.evaluation.intervals import CONFIDENCE, REPS
from ucpr_gym.evaluation.leaderboard import MIN_TRAINING_SEEDS, PROTOCOLS, Protocol, read_board
from ucpr_gym.evaluation.loop import TABLE_COLUMNS
from ucpr_gym.evaluation.reporting import estimate_cell, seeds_text

__all__ = ["PAGE", "REGENERATE", "board_path", "load_boards", "render", "stale"]

#: The page's file name, in the folder of the leaderboard files.
PAGE = "leaderboard.md"
#: The command that regenerates the page (from the repository root).
REGENERATE = "python scripts/leaderboard.py"
_HEADINGS = {name: (head, scale) for name, head, scale in TABLE_COLUMNS}


def board_path(folder: Path, env_id: str) -> Path:
    """Where the leaderboard file of ``env_id`` lives in ``folder``."""
    return Path(folder) / f"leaderboard_{env_id}.csv"


def load_boards(folder: Path) -> dict[str, list[dict[str, str]]]:
    """The rows of each task's leaderboard file in ``folder`` (a task without one: no rows);
    CliError for a file that is not a leaderboard of its env id."""
    boards = {}
    for env_id in PROTOCOLS:
        path = board_path(folder, env_id)
        lines = [line for _, line in read_board(path, env_id)]
        header = path.read_text(encoding="utf-8").splitlines()[0] if lines else ""
        boards[env_id] = list(csv.DictReader([header, *lines])) if lines else []
    return boards


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        return math.nan


def _ranked(rows: Sequence[dict[str, str]], p: Protocol) -> list[tuple[int, dict[str, str]]]:
    sign = -1.0 if p.higher_is_better else 1.0

    def key(row: dict[str, str]) -> tuple[bool, float, str]:
        v = _number(row[p.primary])
        return (not math.isfinite(v), sign * v if math.isfinite(v) else 0.0, row["policy"])

    ordered = sorted(rows, key=key)
    out, rank, last = [], 0, None
    for k, row in enumerate(ordered, start=1):
        value = row[p.primary]
        rank = rank if value == last else k
        last = value
        out.append((rank, row))
    return out


def _protocol_table(boards: Mapping[str, Sequence[dict[str, str]]]) -> list[str]:
    lines = [
        "| task | episode seeds | episodes | split | training budget per seed | ranked by |",
        "|---|---|---|---|---|---|",
    ]
    for env_id, p in PROTOCOLS.items():
        split = f"`{p.split}`: episode *i* replays layout *i*" if p.split else "none"
        budget = f"{p.budget_steps:,} {p.step_unit}" if p.budget_steps else "not fixed yet"
        better = "higher" if p.higher_is_better else "lower"
        lines.append(
            f"| [{env_id}](#{env_id.lower()}) | {seeds_text(p.seeds)} | {p.episodes} | {split} "
            f"| {budget} | {_HEADINGS[p.primary][0]} ({better} is better) |"
        )
    return lines


def _task(env_id: str, rows: Sequence[dict[str, str]]) -> list[str]:
    p = PROTOCOLS[env_id]
    data = board_path(Path("."), env_id).name
    lines = [f"## {env_id}", ""]
    if not rows:
        return [*lines, "No policy on this board yet.", ""]
    lines += [f"Data: [{data}]({data}) (every metric, with its interval).", ""]
    metrics = [(m, *_HEADINGS[m]) for m in p.columns]
    heads = ["#", "policy", "kind", "algo", "framework", "training seeds", "steps"]
    heads += [h for _, h, _ in metrics] + ["wall time per seed [s]"]
    lines += ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    ranked = _ranked(rows, p)
    for rank, r in ranked:
        cells = [str(rank), r["policy"], r["kind"], r["algo"], r["framework"], r["seeds"]]
        cells += [r["steps"]]
        cells += [
            estimate_cell(_number(r[m]), _number(r[f"{m}_lo"]), _number(r[f"{m}_hi"]), k)
            for m, _, k in metrics
        ]
        cells.append(r["wall_time_s_per_seed"])
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    lines += ["", "Commands (the `ucpr evaluate` that wrote each row, its backend):", ""]
    by_command: dict[tuple[str, str], list[str]] = {}
    for _, r in ranked:
        by_command.setdefault((r["command"], r["backend"]), []).append(r["policy"])
    for (command, backend), names in by_command.items():
        lines.append(f"- {', '.join(names)} ({backend}): `{command}`")
    configs = {r["policy"]: r["train_config"] for _, r in ranked if r["train_config"]}
    if configs:
        lines += ["", "Training configs (`ucpr train --config`):", ""]
        lines += [f"- {name}: `{config}`" for name, config in configs.items()]
    return [*lines, ""]


def render(boards: Mapping[str, Sequence[dict[str, str]]]) -> str:
    """The page for the rows of each task (:func:`load_boards`)."""
    pct = f"{100 * CONFIDENCE:.0f} %"
    lines = [
        "# Leaderboard",
        "",
        f"<!-- Generated from the leaderboard_<env id>.csv files by `{REGENERATE}`; "
        "do not edit. -->",
        "",
        "One table per task, one row per policy, every row evaluated on the task's protocol "
        "below. The rows are data files written by `ucpr evaluate … --leaderboard "
        "docs/results/leaderboard_<env id>.csv [--policy-name NAME]`, which refuses a row off "
        "the protocol; this page is generated from them.",
        "",
        "## Protocol",
        "",
        f"- Statistic: a learned policy is the interquartile mean (IQM) across at least "
        f"{MIN_TRAINING_SEEDS} training seeds (one run folder each) of each seed's mean over "
        f"the episodes, with the {pct} stratified-bootstrap interval across seeds ({REPS} "
        f"replicates); a scripted baseline (deterministic given the episode seed) is the mean "
        f"over the episodes with the {pct} bootstrap interval over episodes. Each cell is "
        f"`estimate [{pct} CI]`.",
        "- Every policy of a task runs the same episodes: the seeds below are held out (training "
        "and tuning use seeds below 10000), with the env's default arguments.",
        "- Steps: environment steps trained per seed (PPO trains whole rollouts, so a few "
        "more than the budget); wall time: seconds of training per seed, as recorded in the "
        "run folders (empty where not recorded).",
        "",
        *_protocol_table(boards),
        "",
    ]
    for env_id in PROTOCOLS:
        lines += _task(env_id, boards.get(env_id, ()))
    return "\n".join(lines)


def stale(folder: Path) -> str | None:
    """None if ``folder``'s page is what its leaderboard files render, else the reason (naming
    the command that regenerates it)."""
    page = Path(folder) / PAGE
    want = render(load_boards(folder))
    try:
        have = page.read_text(encoding="utf-8")
    except FileNotFoundError:
        have = None
    if have == want:
        return None
    what = "is missing" if have is None else "is out of date with its data"
    return f"{page} {what}: run `{REGENERATE}` and commit the page"

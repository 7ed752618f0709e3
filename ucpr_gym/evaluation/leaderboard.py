"""The leaderboard of each task: one CSV per env id (``docs/results/leaderboard_<env id>.csv``),
one row per policy, every row on the task's one :class:`Protocol`.

``ucpr evaluate … --leaderboard FILE [--policy-name NAME]`` writes a row for each policy it
evaluated (:func:`update_board`): the row of a policy already in the file is replaced in its
place, a new one is appended, and every other line of the file is kept byte-for-byte. The file
is rewritten atomically (:func:`ucpr_gym.durable.replace_file`) under an exclusive lock on its
folder, so two evaluations writing one board at once both land.

The statistic is the one of ``results.csv`` (:mod:`ucpr_gym.evaluation.reporting`): a learned
policy is the IQM across its training seeds (at least :data:`MIN_TRAINING_SEEDS`, one run
folder each) with the 95 % stratified-bootstrap interval across seeds; a scripted baseline is
the mean over the episodes with the bootstrap interval over episodes. :func:`check_request`
refuses, before any episode runs, a row off the protocol (other episode seeds or count, another
split, non-default env kwargs) or a learned policy with fewer seeds, so a file holds one
protocol.

Columns (:data:`COLUMNS`): ``env``, ``policy``, ``kind`` (learned/scripted), ``algo``,
``framework``, ``train_config``, ``seeds`` (training seeds, e.g. ``0-4``; empty for scripted),
``n_seeds``, ``steps`` (environment steps trained per seed; empty for scripted),
``wall_time_s_per_seed`` (mean ``wall_time_s`` of the runs' ``config.yml``; empty where a run
did not record it), ``episodes``, ``eval_seeds``, ``split``, ``backend``, ``statistic``, then
every metric of ``results.csv`` with its ``_lo``/``_hi`` (:data:`METRIC_COLUMNS`, the
reproducible ones: no wall-clock timings; the episode length as ``episode_steps``), and last
``command`` (the ``ucpr evaluate`` command). The page is rendered from these files by
:mod:`ucpr_gym.evaluation.leaderboard_page`.
"""

from __future__ import annotations

import contextlib
import csv
import fcntl
import io
import math
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ucpr_gym.config_io import CONFIG_DIR
from ucpr_gym.durable import replace_file
from ucpr_gym.errors import CliError
from ucpr_gym.evaluation import reporting
from ucpr_gym.evaluation.loop import MASTS_METRICS, METRICS, TIMINGS
from ucpr_gym.evaluation.reporting import PolicyRuns
from ucpr_gym.seeds import HELD_OUT_SEED

__all__ = [
    "COLUMNS",
    "METRIC_COLUMNS",
    "MIN_TRAINING_SEEDS",
    "PROTOCOLS",
    "Protocol",
    "board_rows",
    "check_request",
    "read_board",
    "seeds_text",
    "update_board",
]

#: Training seeds (run folders) a learned policy needs for a row.
MIN_TRAINING_SEEDS = 5


@dataclass(frozen=True)
class Protocol:
    """How every row of one task's leaderboard is evaluated, and how the page ranks them.

    ``first_seed`` … ``first_seed + episodes − 1`` are the episode seeds (on a scenario-bank env
    episode ``i`` also replays layout ``i`` of ``split``, so ``episodes`` is the split's layout
    count); ``budget_steps`` the training budget per seed (None: not fixed yet); ``primary``
    the metric the page sorts by (``higher_is_better`` its direction); ``columns`` the metrics
    the page shows (the file has them all); ``step_unit`` what one env step is."""

    env_id: str
    first_seed: int
    episodes: int
    split: str | None
    budget_steps: int | None
    primary: str
    higher_is_better: bool
    columns: tuple[str, ...]
    step_unit: str = "env steps"

    @property
    def seeds(self) -> list[int]:
        """The episode seeds."""
        return list(range(self.first_seed, self.first_seed + self.episodes))


#: The protocol of each task that has a leaderboard.
PROTOCOLS = {
    "UCPR-v0": Protocol(
        "UCPR-v0",
        HELD_OUT_SEED,
        100,
        None,
        1_000_000,
        "rms_error_m",
        False,
        ("rms_error_m", "max_error_m", "slack_events", "tension_ripple_n_s", "episode_return")
        + ("success",),
    ),
    "UCPR-Masts-v1": Protocol(
        "UCPR-Masts-v1",
        HELD_OUT_SEED,
        200,
        "test",
        100_000,
        "success",
        True,
        tuple(m for m in MASTS_METRICS if m not in TIMINGS),
        "env steps (decisions at 2 Hz, 40 per loop)",
    ),
}
#: A metric's column name where it differs from the metric's (``steps`` is the training budget).
_RENAMED = {"steps": "episode_steps"}
_BOARD_METRICS = tuple((m, _RENAMED.get(m, m)) for m in METRICS if m not in TIMINGS)
#: The metric columns of a row: every reproducible metric of ``results.csv`` with its interval
#: (the episode length ``steps`` as ``episode_steps``).
METRIC_COLUMNS = tuple(f"{c}{s}" for _, c in _BOARD_METRICS for s in ("", "_lo", "_hi"))
_HEAD = (
    "env",
    "policy",
    "kind",
    "algo",
    "framework",
    "train_config",
    "seeds",
    "n_seeds",
    "steps",
    "wall_time_s_per_seed",
    "episodes",
    "eval_seeds",
    "split",
    "backend",
    "statistic",
)
#: Every column of a leaderboard file, in order.
COLUMNS = (*_HEAD, *METRIC_COLUMNS, "command")


def seeds_text(seeds: Sequence[int]) -> str:
    """``0-4`` for a consecutive run of seeds, else a comma list (``0,2,5``)."""
    return reporting.seeds_text(seeds, "-", ",")


def _protocol(env_id: str) -> Protocol:
    if env_id not in PROTOCOLS:
        raise CliError(f"--leaderboard: {env_id} has no leaderboard (only {', '.join(PROTOCOLS)})")
    return PROTOCOLS[env_id]


def _one_line(value: str) -> str:
    return value.replace("\r", "\\r").replace("\n", "\\n")


def _format(value: Any) -> str:
    if isinstance(value, bool):
        return str(int(value))
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else str(value)
    return _one_line(str(value))


def _csv_line(values: Sequence[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(values)
    return buf.getvalue()


def check_request(
    path: Path,
    env_id: str,
    env_kwargs: dict[str, Any],
    seeds: Sequence[int],
    split: str | None,
    training_seeds: Sequence[Sequence[int | None]],
    n_scripted: int,
    policy_name: str | None,
) -> None:
    """Raise CliError (one line) unless ``ucpr evaluate`` may write these rows to ``path``: the
    task has a protocol and the evaluation follows it, every learned policy (``training_seeds``:
    the seed of each of its runs, None where unknown) has at least :data:`MIN_TRAINING_SEEDS`
    run folders with distinct seeds, ``--policy-name`` names exactly one policy, and
    ``path`` is absent or a leaderboard of ``env_id`` (:func:`read_board`)."""
    p = _protocol(env_id)
    other = {k: v for k, v in env_kwargs.items() if k != "split"}
    if list(seeds) != p.seeds or split != p.split or other:
        what = f"{p.episodes} episodes on seeds {seeds_text(p.seeds)}"
        what += f", split {p.split}" if p.split else ""
        got = f"{len(seeds)} episodes on seeds {seeds_text(seeds)}" if seeds else "no episode"
        got += f", split {split}" if split else ""
        got += f", env kwargs {other}" if other else ""
        raise CliError(
            f"--leaderboard: {env_id}'s protocol is {what} with the env's default kwargs "
            f"(--seed {p.first_seed} --episodes {p.episodes}); this evaluation is {got}"
        )
    for seeds_of in training_seeds:
        if len(seeds_of) < MIN_TRAINING_SEEDS:
            raise CliError(
                f"--leaderboard: a learned policy needs >= {MIN_TRAINING_SEEDS} training seeds "
                f"(one run folder each, given to one --model); got {len(seeds_of)}"
            )
        known = [s for s in seeds_of if s is not None]
        if len(set(known)) != len(known):
            raise CliError(
                f"--leaderboard: the runs of one policy must have distinct training seeds; "
                f"got {', '.join(map(str, known))}"
            )
    n = len(training_seeds) + n_scripted
    if policy_name is not None and n != 1:
        raise CliError(
            f"--policy-name names one policy; this evaluation has {n} (give one --model and "
            "--baselines none, or one baseline)"
        )
    if policy_name is not None and not policy_name.strip():
        raise CliError("--policy-name: empty name")
    read_board(path, env_id)


def read_board(path: Path, env_id: str) -> list[tuple[str, str]]:
    """``(policy, line)`` of every row of the leaderboard ``path`` (empty if it does not exist);
    CliError if it is not a leaderboard of ``env_id`` with :data:`COLUMNS`."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        return []
    except (OSError, UnicodeDecodeError) as exc:
        raise CliError(f"--leaderboard {path}: cannot read it ({exc})") from None
    lines = text.splitlines(keepends=True)
    if not lines or lines[0] != _csv_line(COLUMNS):
        raise CliError(
            f"--leaderboard {path}: not a leaderboard file (its header is not the columns "
            "ucpr evaluate writes); give a new file or an earlier leaderboard"
        )
    rows = []
    for k, line in enumerate(lines[1:], start=2):
        values = next(csv.reader([line]), [])
        if len(values) != len(COLUMNS) or not line.endswith("\n"):
            raise CliError(f"--leaderboard {path}: line {k} is not a row of {len(COLUMNS)} fields")
        if values[0] != env_id:
            raise CliError(
                f"--leaderboard {path}: line {k} is a row of {values[0]}, not {env_id} "
                "(one file per env id)"
            )
        rows.append((values[1], line))
    return rows


def _shipped_path(config: str) -> str:
    """An absolute path inside the project (``ucpr imitate`` records its shipped default config
    that way) as the path from the project's root, ``configs/…``; any other as recorded."""
    path = Path(config)
    if not path.is_absolute():
        return config
    try:
        return path.resolve().relative_to(CONFIG_DIR.parent.resolve()).as_posix()
    except ValueError:
        return config


def board_rows(
    policies: Sequence[PolicyRuns],
    configs: Sequence[Sequence[dict[str, Any]]],
    meta: dict[str, Any],
    policy_name: str | None = None,
) -> list[dict[str, str]]:
    """One leaderboard row per policy of an evaluation, as strings.

    ``configs[i]``: the ``config.yml`` of each run of ``policies[i]`` (empty for a scripted
    one); ``meta``: ``env_id``, ``seeds``, ``split``, ``backend``, ``command`` (as for
    :func:`~ucpr_gym.evaluation.reporting.write_reports`); ``policy_name`` names the row of
    the only policy instead of its label."""
    rows = []
    for p, cfgs in zip(policies, configs, strict=True):
        learned = not p.scripted
        steps = sorted({str(c.get("n_timesteps_trained", "")) for c in cfgs})
        walls = [c.get("wall_time_s") for c in cfgs]
        known = cfgs and all(isinstance(w, int | float) for w in walls)
        seeds = [s for s in p.training_seeds if s is not None]
        row: dict[str, Any] = {
            "env": meta["env_id"],
            "policy": policy_name if policy_name is not None else p.label,
            "kind": "learned" if learned else "scripted",
            # a fitted run's method (bc+dagger, oracle-student dagger), else the algorithm
            "algo": (cfgs[0].get("method") or cfgs[0].get("algo", "")) if learned else "",
            "framework": cfgs[0].get("framework", "sb3") if learned else "",
            "train_config": _shipped_path(cfgs[0].get("config", "")) if learned else "",
            "seeds": seeds_text(sorted(seeds)) if learned and len(seeds) == len(p.results) else "",
            "n_seeds": len(p.results) if learned else "",
            "steps": ";".join(steps) if learned else "",
            "wall_time_s_per_seed": round(sum(walls) / len(walls), 3) if known else "",
            "episodes": p.episodes,
            "eval_seeds": seeds_text(meta["seeds"]),
            "split": meta.get("split") or "",
            "backend": meta.get("backend", ""),
            "statistic": f"IQM {p.interval_kind}" if learned else f"mean {p.interval_kind}",
        }
        for m, c in _BOARD_METRICS:
            row[c], row[f"{c}_lo"], row[f"{c}_hi"] = p.estimate(m)
        row["command"] = meta.get("command") or ""
        rows.append({k: _format(row[k]) for k in COLUMNS})
    return rows


@contextlib.contextmanager
def _locked(folder: Path) -> Iterator[None]:
    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock


def update_board(path: Path, env_id: str, rows: Sequence[dict[str, str]]) -> list[str]:
    """Add or replace ``rows`` (:func:`board_rows`) in the leaderboard ``path`` (created with
    its header if absent), keeping every other line byte-for-byte; returns the policies
    written. Atomic: a failure leaves ``path`` as it was."""
    path = Path(path)
    folder = path.resolve().parent
    folder.mkdir(parents=True, exist_ok=True)
    with _locked(folder):
        old = read_board(path, env_id)
        new = {r["policy"]: _csv_line([r[c] for c in COLUMNS]) for r in rows}
        lines = [new.pop(name, line) for name, line in old]  # replaced in place
        lines += list(new.values())  # the policies not on the board yet
        replace_file(path, _csv_line(COLUMNS) + "".join(lines))
    return [r["policy"] for r in rows]

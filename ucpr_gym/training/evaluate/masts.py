"""``ucpr evaluate`` on the masts envs: the scenario-bank split, one layout per episode, and
the masts table and figures.

On an env with a scenario bank (``UCPR-Masts-v1``) the episodes run on the ``--split``
layouts (default ``test``; training draws from ``train``, ``ucpr tune`` scores its trials on
``validation``), one layout per episode: episode ``i`` (seed ``seed + i``) replays layout ``i``
of the split at the env's ``difficulty`` (or ``max_obstacles``: the layouts its resets draw
from, bank order; the seed draws the robot's
randomisation), so every policy meets the same layouts and no layout twice; the episode count
is capped at the split's layout count.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ucpr_gym.durable import naming_file
from ucpr_gym.envs.masts.v0 import UcprMastsEnv
from ucpr_gym.errors import CliError
from ucpr_gym.evaluation.loop import MASTS_METRICS
from ucpr_gym.evaluation.reporting import PolicyRuns, results_table
from ucpr_gym.masts.scenario_bank import SPLIT_SEEDS

__all__ = [
    "BANKED_ENVS",
    "DEFAULT_SPLIT",
    "SPLITS",
    "VALIDATION_SPLIT",
    "bank_episodes",
    "evaluation_split",
    "is_masts",
    "write_masts",
]

SPLITS = tuple(SPLIT_SEEDS)
DEFAULT_SPLIT = "test"
#: The split ``ucpr tune`` scores its trials on (whatever split they train on).
VALIDATION_SPLIT = "validation"
#: Env ids whose layouts come from a scenario bank with train/test/validation splits.
BANKED_ENVS = ("UCPR-Masts-v1",)


def evaluation_split(
    env_id: str, split: str | None, cli_kwargs: dict[str, Any], env_kwargs: dict[str, Any]
) -> dict[str, Any]:
    """``env_kwargs`` with the evaluation's split: ``--split``, else ``--env-kwargs split=``,
    else test — never the models' recorded (training) split."""
    if env_id not in BANKED_ENVS:
        if split is not None:
            raise CliError(
                f"--split: {env_id} has no scenario bank (only {', '.join(BANKED_ENVS)})"
            )
        return env_kwargs
    chosen = split or cli_kwargs.get("split", DEFAULT_SPLIT)
    if cli_kwargs.get("split", chosen) != chosen:
        raise CliError(
            f"--split {chosen} contradicts --env-kwargs split={cli_kwargs['split']}; give one"
        )
    return {**env_kwargs, "split": chosen}


def bank_episodes(probe: Any, n: int) -> list[dict[str, Any]] | None:
    """One ``{"bank_index": j}`` per episode: the layouts the probe env's resets draw from
    (its ``layout_pool``: its split's layouts of the levels of its ``difficulty`` or of its
    ``max_obstacles``), in bank order, at most ``n``; None for an env without a scenario bank."""
    base = probe.unwrapped
    if not hasattr(base, "bank"):
        return None
    pool = base.layout_pool
    if len(pool) == 0:
        raise CliError(f"the scenario bank has no {base.split} layouts at {base.pool_name}")
    if len(pool) < n:
        print(
            f"note: the {base.split} split has {len(pool)} layouts at {base.pool_name}; "
            f"evaluating {len(pool)} episodes (one per layout)"
        )
    return [{"bank_index": int(j)} for j in pool[:n]]


def is_masts(probe: Any) -> bool:
    """Whether the env is a masts env (it has the masts table and figures)."""
    return isinstance(probe.unwrapped, UcprMastsEnv)


def write_masts(
    out: Path,
    policies: Sequence[PolicyRuns],
    traces: dict[str, list[dict[str, Any]]],
    env_id: str,
    env_kwargs: dict[str, Any],
    seed: int,
    layouts: list[dict[str, Any]] | None,
) -> str:
    """``masts.md`` (the masts columns, with the intervals of ``results.md``) and the masts
    figures of the first episode; returns the table."""
    from ucpr_gym.figures.masts import plot_masts  # optional: matplotlib

    plot_masts(out, traces, env_id, env_kwargs, seed, layouts)
    table = results_table(policies, MASTS_METRICS)
    with naming_file(Path(out) / "masts.md"):
        (Path(out) / "masts.md").write_text(table)
    return table

"""Join expert-rollouts files of ``ucpr imitate`` into one, optionally re-laid-out
(:func:`join_files`; the command is ``python -m ucpr_gym.cli.expert_data``).

Every input is an ``expert_rollouts.npz``
(:func:`~ucpr_gym.training.imitation.rollouts.save_rollouts`) of the same env, expert and
``--layouts``; their episodes are concatenated in the order
given (the seeds of the inputs must be disjoint) into ``OUT.npz``, which ``ucpr imitate
--expert-data`` reads like a collected file. With ``--env-kwargs`` (bare: the env's defaults)
the output is for exactly those env kwargs: every input's observations are re-laid-out, entry
by entry by name, from its own kwargs' observation to theirs (each entry must be one of the
input's). That is only right for kwargs that change the observation alone: e.g. episodes
collected with ``previous_action=true`` become those of the default observation (the expert
reads the env, not the observation, so the episodes are the same; ``tests/training/test_imitate.py``
checks it against a direct collection), and one collection serves both arms of that ablation.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ucpr_gym.errors import CliError
from ucpr_gym.training.imitation.rollouts import Rollouts, load_rollouts, save_rollouts
from ucpr_gym.training.sb3.environments import make_env_fn

__all__ = ["join_files", "join_rollouts", "relayout"]

_SAME = ("env", "expert", "layouts", "env_kwargs")


def join_rollouts(parts: Sequence[tuple[Rollouts, dict[str, Any]]]) -> tuple[Rollouts, dict]:
    """Concatenate episodes (renumbered in order); the metadata must agree but for the seeds,
    which must be disjoint and are concatenated."""
    if not parts:
        raise ValueError("no rollouts to join")
    meta0 = parts[0][1]
    seeds: list[int] = []
    for i, (_, meta) in enumerate(parts):
        for key in _SAME:
            if meta.get(key) != meta0.get(key):
                raise ValueError(
                    f"input {i + 1} has {key}={meta.get(key)!r}, input 1 {meta0.get(key)!r}"
                )
        seeds += list(meta["seeds"])
    if len(set(seeds)) != len(seeds):
        raise ValueError("the inputs share episode seeds: they hold the same episodes twice")
    offsets = np.cumsum([0] + [len(d.returns) for d, _ in parts[:-1]])
    data = Rollouts(
        np.concatenate([d.obs for d, _ in parts]),
        np.concatenate([d.expert_action for d, _ in parts]),
        np.concatenate([d.episode + o for (d, _), o in zip(parts, offsets, strict=True)]),
        np.concatenate([d.reward for d, _ in parts]),
        [r for d, _ in parts for r in d.returns],
        [s for d, _ in parts for s in d.successes],
    )
    return data, {**meta0, "seeds": seeds}


def relayout(data: Rollouts, names_from: Sequence[str], names_to: Sequence[str]) -> Rollouts:
    """``data`` with observations of entries ``names_from`` re-laid-out as ``names_to``."""
    index = {n: i for i, n in enumerate(names_from)}
    missing = [n for n in names_to if n not in index]
    if missing:
        raise ValueError(f"the inputs' observations have no {', '.join(missing[:5])}")
    cols = np.array([index[n] for n in names_to], dtype=int)
    return Rollouts(
        data.obs[:, cols],
        data.expert_action,
        data.episode,
        data.reward,
        data.returns,
        data.successes,
    )


def _names(env_id: str, env_kwargs: dict[str, Any]) -> list[str]:
    env = make_env_fn(env_id, env_kwargs)
    try:
        return list(env.unwrapped.observation_names)
    finally:
        env.close()


def join_files(
    out: Path, inputs: Sequence[Path], env_kwargs: dict[str, Any] | None = None, joined_by: str = ""
) -> Rollouts:
    """Join the expert-rollouts files ``inputs`` into ``out`` (a new file); returns the joined
    episodes. ``env_kwargs`` (None: the inputs' own, which must agree): re-lay every input's
    observations out for these kwargs (:func:`relayout`). ``joined_by`` is recorded."""
    if out.exists():
        raise CliError(f"{out} exists; give a new file")
    parts = []
    for path in inputs:
        try:
            parts.append(load_rollouts(path))
        except ValueError as err:
            raise CliError(str(err)) from None
    if env_kwargs is not None:
        target = json.loads(json.dumps(env_kwargs))
        names: dict[str, list[str]] = {}

        def names_of(env_id: str, kwargs: dict[str, Any]) -> list[str]:
            key = json.dumps([env_id, kwargs], sort_keys=True)
            if key not in names:
                names[key] = _names(env_id, kwargs)
            return names[key]

        parts = [
            (
                relayout(d, names_of(m["env"], m["env_kwargs"]), names_of(m["env"], target)),
                {**m, "env_kwargs": target},
            )
            for d, m in parts
        ]
    data, meta = join_rollouts(parts)
    meta["joined_by"] = joined_by
    save_rollouts(out, data, meta)
    return data

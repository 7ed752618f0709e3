"""Train one SB3 run per seed (:func:`train_seeds`); :func:`train` (one run) is
:func:`ucpr_gym.training.sb3.run.train`, :func:`parse_seeds` reads ``--seeds`` lists
(:mod:`ucpr_gym.training.sb3.seeds`).

The command is ``ucpr train`` (:mod:`ucpr_gym.cli.train`, which imports this module once it has
checked that the ``train`` extra is installed: it imports stable-baselines3 and torch).
"""

from __future__ import annotations

import shlex
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ucpr_gym.errors import CliError
from ucpr_gym.training.sb3.factory import (
    check_algo,
    check_env_id,
    default_config_path,
    load_hyperparams,
    require_extra,
)
from ucpr_gym.training.sb3.run import train
from ucpr_gym.training.sb3.seeds import MAX_SEEDS, check_seed, parse_seeds

__all__ = ["MAX_SEEDS", "parse_seeds", "train", "train_seeds"]


def train_seeds(
    env_id: str,
    algo: str,
    seeds: Sequence[int],
    config: Path | None = None,
    n_envs: int | None = None,
    command: str = "",
    **kwargs: Any,
) -> list[Path]:
    """Train one run per seed with :func:`train` (same arguments otherwise); returns the run
    folders in seed order. Every seed is checked before the first run starts; ``command``
    (the ``--seeds`` command line) is recorded per run with ``--seed <s>`` in its place."""
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise CliError("--seeds: no seed given")
    if kwargs.get("resume") is not None:
        raise CliError("--seeds cannot --resume: resume one run with --seed")
    check_env_id(env_id)
    require_extra(("stable_baselines3", "torch"))
    check_algo(algo)  # (its framework may be the config's)
    config = default_config_path(algo, env_id) if config is None else Path(config)
    _, hyper = load_hyperparams(config, algo, env_id, kwargs.get("framework"))
    for s in seeds:  # the range check train() makes, for every seed before any run
        try:
            check_seed(s, int(n_envs if n_envs is not None else hyper.get("n_envs", 1)))
        except CliError as err:
            raise CliError(f"--seeds: {str(err).removeprefix('--seed ')}") from None
    runs = []
    for s in seeds:
        one = _seed_command(command, s)
        runs.append(train(env_id, algo, config, seed=s, n_envs=n_envs, command=one, **kwargs))
    return runs


def _seed_command(command: str, seed: int) -> str:
    """``command`` with its ``--seeds X`` replaced by ``--seed <seed>`` (in place)."""
    words, out = shlex.split(command), []
    it = iter(words)
    for w in it:
        if w == "--seeds":
            next(it, None)
            out += ["--seed", str(seed)]
        elif w.startswith("--seeds="):
            out += ["--seed", str(seed)]
        else:
            out.append(w)
    return shlex.join(out)

"""Train one SB3 run per seed (:func:`train_seeds`) and read ``--seeds`` lists
(:func:`parse_seeds`); :func:`train` (one run) is :func:`ucpr_gym.training.sb3.run.train`.

The command is ``ucpr train`` (:mod:`ucpr_gym.cli.train`).
"""

from __future__ import annotations

import re
import shlex
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ucpr_gym.errors import CliError
from ucpr_gym.training.sb3.factory import (
    algo_class,
    check_env_id,
    default_config_path,
    load_hyperparams,
    require_extra,
)
from ucpr_gym.training.sb3.run import EVAL_SEED_OFFSET, check_seed, train  # noqa: F401

__all__ = ["MAX_SEEDS", "parse_seeds", "train", "train_seeds"]

#: Most runs one ``--seeds`` may start (a typo like ``0-1000`` should not train for days).
MAX_SEEDS = 100
_ITEM = re.compile(r"^(\d+)(?:-(\d+))?$")


def parse_seeds(text: str) -> list[int]:
    """``0-4`` → [0, 1, 2, 3, 4]; ``0,2,5`` → [0, 2, 5]; ranges and numbers may be mixed
    (``0-2,10``). Raises ValueError naming the bad part (empty range, repeats, > MAX_SEEDS)."""
    seeds: list[int] = []
    for item in str(text).split(","):
        match = _ITEM.match(item.strip())
        if match is None:
            raise ValueError(
                f"--seeds: expected seeds ≥ 0 as a range LOW-HIGH (0-4) or a list (0,2,5), "
                f"got {item.strip()!r}"
            )
        lo, hi = int(match[1]), int(match[2] if match[2] is not None else match[1])
        if hi < lo:
            raise ValueError(f"--seeds: the range {item.strip()} is empty (LOW-HIGH, LOW ≤ HIGH)")
        if hi - lo + 1 + len(seeds) > MAX_SEEDS:
            raise ValueError(f"--seeds {text}: more than {MAX_SEEDS} seeds")
        seeds += range(lo, hi + 1)
    repeated = sorted({s for s in seeds if seeds.count(s) > 1})
    if repeated:
        raise ValueError(f"--seeds {text}: seed {repeated[0]} appears twice")
    return seeds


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
    algo_class(algo)
    config = default_config_path(algo, env_id) if config is None else Path(config)
    _, hyper = load_hyperparams(config, algo, env_id)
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

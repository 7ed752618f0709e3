"""The seeds of training runs: ``--seeds`` lists (:func:`parse_seeds`), the range a training
seed may take (:func:`check_seed`) and the offset of the evaluation callback's seeds.

No optional dependency: ``ucpr train``'s parser reads ``--seeds`` with :func:`parse_seeds`.
"""

from __future__ import annotations

import re

from ucpr_gym.errors import CliError

__all__ = ["EVAL_SEED_OFFSET", "MAX_SEED", "MAX_SEEDS", "check_seed", "parse_seeds"]

#: The EvalCallback's env is seeded ``seed + EVAL_SEED_OFFSET``.
EVAL_SEED_OFFSET = 1000
#: Largest seed numpy's legacy seeding (SB3's ``set_random_seed``) accepts.
MAX_SEED = 2**32 - 1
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


def check_seed(seed: int, n_envs: int) -> None:
    """``seed`` … ``seed + n_envs − 1`` and the evaluation seeds stay in 0…MAX_SEED."""
    top = MAX_SEED - EVAL_SEED_OFFSET - n_envs
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= top:
        raise CliError(f"--seed must be an integer in 0…{top}, got {seed!r}")

"""The seed split every training, tuning and analysis command keeps to.

Episode seeds from :data:`HELD_OUT_SEED` on are the held-out evaluation seeds of ``ucpr
evaluate`` (10000-10019 by default, and the Masts-v1 test split's 10000-10199): nothing is
trained, tuned or picked on them. Below it lie the training seeds and the validation seeds
that the commands choose on (e.g. the oracle student's 5000-5019, ``ucpr tune``'s
``validation.seed``).
"""

from __future__ import annotations

__all__ = ["HELD_OUT_SEED", "seed_range_below_held_out"]

#: The first held-out evaluation seed.
HELD_OUT_SEED = 10_000


def seed_range_below_held_out(text: str, flag: str = "--seeds") -> list[int]:
    """The seeds of ``"lo-hi"`` (or one ``"s"``), inclusive; refused (``SystemExit`` with a
    one-line message naming ``flag``) if empty, unparsable or reaching the held-out seeds."""
    lo, _, hi = str(text).partition("-")
    try:
        seeds = list(range(int(lo), int(hi or lo) + 1))
    except ValueError:
        raise SystemExit(f"{flag} must be a range like 100-119, got {text!r}") from None
    if not seeds or seeds[0] < 0 or seeds[-1] >= HELD_OUT_SEED:
        raise SystemExit(
            f"{flag} must be a non-empty range of seeds in 0-{HELD_OUT_SEED - 1} (the held-out "
            f"evaluation seeds start at {HELD_OUT_SEED}), got {text!r}"
        )
    return seeds

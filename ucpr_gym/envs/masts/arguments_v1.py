"""The constructor arguments ``UCPR-Masts-v1`` adds to v0's, checked, and its scenario bank.

Each check raises ``ValueError`` with one line naming the bad value and what is allowed, in
the order :class:`MastsV1Arguments.checked` lists them (the env checks these before v0's).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ucpr_gym.masts.scenario_bank import LEVELS, SPLIT_SEEDS, ScenarioBank

__all__ = ["DIFFICULTY", "MastsV1Arguments", "load_bank_for"]

#: Named difficulty levels: the obstacle counts a reset draws from.
DIFFICULTY = {"easy": (1,), "medium": (2,), "hard": (3,), "mixed": LEVELS}


@dataclass(frozen=True)
class MastsV1Arguments:
    """v1's own arguments, checked: ``levels`` are the obstacle counts a reset draws from
    (``difficulty`` or ``max_obstacles``), ``steps_per_decision`` the control steps per
    decision (``control_hz / decision_hz``)."""

    split: str
    difficulty: str
    levels: tuple[int, ...]
    previous_action: bool
    omit_observation: tuple[str, ...]
    decision_hz: float
    steps_per_decision: int

    @classmethod
    def checked(
        cls,
        *,
        split: Any,
        previous_action: Any,
        omit_observation: Any,
        difficulty: Any,
        max_obstacles: Any,
        control_hz: Any,
        decision_hz: Any,
    ) -> MastsV1Arguments:
        """The arguments, checked in this order: ``split``, ``previous_action``,
        ``omit_observation``, ``difficulty``, ``max_obstacles``, ``decision_hz``."""
        if split not in SPLIT_SEEDS:
            raise ValueError(f"split must be one of {sorted(SPLIT_SEEDS)}, got {split!r}")
        if not isinstance(previous_action, bool):
            raise ValueError(f"previous_action must be True or False, got {previous_action!r}")
        if not isinstance(omit_observation, list | tuple) or not all(
            isinstance(g, str) for g in omit_observation
        ):
            raise ValueError(
                f"omit_observation must be a list of observation group names, "
                f"got {omit_observation!r}"
            )
        if difficulty not in DIFFICULTY:
            raise ValueError(f"difficulty must be one of {list(DIFFICULTY)}, got {difficulty!r}")
        levels = DIFFICULTY[difficulty]
        if max_obstacles is not None:
            if isinstance(max_obstacles, bool) or max_obstacles not in LEVELS:
                raise ValueError(
                    f"max_obstacles must be one of the bank's levels {list(LEVELS)} (or None: "
                    f"use difficulty), got {max_obstacles!r}"
                )
            if difficulty != "easy":
                raise ValueError(
                    f"give difficulty or max_obstacles, not both (got difficulty={difficulty!r}"
                    f", max_obstacles={max_obstacles!r})"
                )
            levels = tuple(n for n in LEVELS if n <= max_obstacles)
        try:
            ratio = float(control_hz) / float(decision_hz)
        except (TypeError, ValueError, ZeroDivisionError):
            raise ValueError(
                f"decision_hz must be a positive number, got {decision_hz!r}"
            ) from None
        if not (np.isfinite(ratio) and ratio >= 1 and abs(ratio - round(ratio)) < 1e-9):
            raise ValueError(
                f"decision_hz must divide control_hz={control_hz} (a positive divisor), "
                f"got {decision_hz!r}"
            )
        return cls(
            split=split,
            difficulty=difficulty,
            levels=levels,
            previous_action=previous_action,
            omit_observation=tuple(omit_observation),
            decision_hz=float(decision_hz),
            steps_per_decision=round(ratio),
        )


def load_bank_for(bank: Any, path: Any, planner: Any, speed: Any, control_hz: Any) -> ScenarioBank:
    """The scenario bank ``bank`` (a file; None: the packaged one), refused if it was made for
    another reference than ``path``, ``planner``, ``speed`` and ``control_hz`` (a path given as
    a string is compared; a bank without a recorded reference is not)."""
    loaded = ScenarioBank.load(bank)
    ref = loaded.meta.get("reference", {})
    given = {"path": path, "planner": planner, "speed": float(speed), "control_hz": control_hz}
    if isinstance(path, str) and ref and any(ref.get(k) != v for k, v in given.items()):
        raise ValueError(
            f"the scenario bank {loaded.path} was made for the reference {ref}, got "
            f"{given}; generate a bank for it with scripts/make_scenario_bank.py"
        )
    return loaded

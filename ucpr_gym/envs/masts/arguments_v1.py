"""The constructor arguments ``UCPR-Masts-v1`` adds to v0's, checked, and its scenario bank.

Each check raises ``ValueError`` with one line naming the bad value and what is allowed, in
the order :class:`MastsV1Arguments.checked` lists them (the env checks these before v0's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ucpr_gym.envs.arguments import MAX_EPISODE_STEPS
from ucpr_gym.masts.scenario_bank import LEVELS, SPLIT_SEEDS, ScenarioBank

__all__ = ["DIFFICULTY", "MastsV1Arguments", "bank_index_option", "load_bank_for"]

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

    @property
    def pool_name(self) -> str:
        """The layouts' levels as the arguments name them: ``difficulty 'easy'``, or
        ``max_obstacles=2`` where ``max_obstacles`` chose other levels than the difficulty."""
        if self.levels == DIFFICULTY[self.difficulty]:
            return f"difficulty {self.difficulty!r}"
        return f"max_obstacles={max(self.levels)}"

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
        ratio = _decision_ratio(control_hz, decision_hz)
        return cls(
            split=split,
            difficulty=difficulty,
            levels=levels,
            previous_action=previous_action,
            omit_observation=tuple(omit_observation),
            decision_hz=float(decision_hz),
            steps_per_decision=ratio,
        )


def _decision_ratio(control_hz: Any, decision_hz: Any) -> int:
    """The control steps per decision, ``control_hz / decision_hz``: a whole number from 1 to
    :data:`~ucpr_gym.envs.arguments.MAX_EPISODE_STEPS`. ``decision_hz`` must be a real number
    (not a bool, not a string such as ``"2"``: nothing is converted silently)."""
    number = isinstance(decision_hz, int | float | np.integer | np.floating)
    if not number or isinstance(decision_hz, bool | np.bool_) or not decision_hz > 0:
        raise ValueError(f"decision_hz must be a positive number, got {decision_hz!r:.40}")
    try:
        ratio = float(control_hz) / float(decision_hz)
    except (TypeError, ValueError, ZeroDivisionError, OverflowError):
        ratio = math.nan  # control_hz is checked (and named) by the v0 arguments
    if not (math.isfinite(ratio) and 1 <= ratio <= MAX_EPISODE_STEPS):
        raise ValueError(
            f"decision_hz must divide control_hz={control_hz!r:.40} (a positive divisor, at "
            f"most {MAX_EPISODE_STEPS:_} control steps per decision), got {decision_hz!r:.40}"
        )
    if abs(ratio - round(ratio)) >= 1e-9:
        raise ValueError(
            f"decision_hz must divide control_hz={control_hz!r:.40} (a positive divisor), "
            f"got {decision_hz!r:.40}"
        )
    return round(ratio)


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


def bank_index_option(bank: ScenarioBank, options: dict[str, Any], split: str) -> int:
    """The layout ``options["bank_index"]`` of a reset: an int (not a bool) indexing ``bank``,
    of the env's ``split`` unless ``options["any_split"]`` is True (the explicit opt-in to
    replay, say, a test layout on a ``split="train"`` env; without it that leak is refused)."""
    index, any_split = options["bank_index"], options.get("any_split", False)
    ok = isinstance(index, int | np.integer) and not isinstance(index, bool | np.bool_)
    if not ok or not 0 <= index < len(bank.level):
        raise ValueError(
            f"options['bank_index'] must be an int in [0, {len(bank.level)}), got {index!r:.40}"
        )
    if not isinstance(any_split, bool):
        raise ValueError(f"options['any_split'] must be True or False, got {any_split!r:.40}")
    layout_split = list(SPLIT_SEEDS)[int(bank.split[index])]
    if layout_split != split and not any_split:
        raise ValueError(
            f"options['bank_index']={int(index)} is a {layout_split} layout and this env's split "
            f"is {split!r}; give options['any_split']=True to replay it anyway"
        )
    return int(index)

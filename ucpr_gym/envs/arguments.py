"""Constructor-argument checks and loaders shared by the UCPR environments.

Each raises ``ValueError`` with one line naming the bad value and what is allowed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from ucpr_gym.params import RobotParams, default_robot, load_robot
from ucpr_gym.planning.timing.feasibility import PlanInfeasibleError, check_feasibility

__all__ = [
    "CHECK_RATE_HZ",
    "MAX_EPISODE_STEPS",
    "bounded_steps",
    "check_reference",
    "check_render_mode",
    "load_robot_arg",
    "positive_int",
    "reward_weights",
    "round_digits",
]

#: Most control steps an episode may have: the per-step plan arrays of an episode take a few
#: hundred bytes per step, so this keeps them below ~0.5 GB.
MAX_EPISODE_STEPS = 1_000_000

#: Rate of the grid on which an env checks its reference (at least 2001 points and every
#: vertex and profile phase boundary are checked too; see ``planning.feasibility``).
CHECK_RATE_HZ = 100.0


def positive_int(name: str, value: object, allow_zero: bool = False) -> int:
    """``value`` as an int if it is an integer ≥ 1 (≥ 0 with ``allow_zero``; not a bool)."""
    ok = isinstance(value, (int, np.integer)) and not isinstance(value, bool)
    if not ok or value < (0 if allow_zero else 1):
        raise ValueError(f"{name} must be an int >= {0 if allow_zero else 1}, got {value!r}")
    return int(value)


def load_robot_arg(robot: str | RobotParams | None) -> RobotParams:
    """The nominal robot: the default one (None), the given RobotParams, or a YAML file."""
    if robot is None:
        return default_robot()
    if isinstance(robot, RobotParams):
        return robot
    return load_robot(robot)


def reward_weights(
    given: Mapping[str, float] | None, defaults: Mapping[str, float]
) -> dict[str, float]:
    """``defaults`` updated with ``given`` (as floats); unknown names and weights that are not
    finite real numbers raise."""
    if given is not None and not isinstance(given, Mapping):
        raise ValueError(f"reward_weights must be a dict of name -> number, got {given!r:.80}")
    unknown = sorted(map(str, set(given or {}) - set(defaults)))
    if unknown:
        raise ValueError(f"unknown reward weight(s) {unknown}; valid: {sorted(defaults)}")
    for name, value in (given or {}).items():
        number = isinstance(value, (int, float, np.integer, np.floating))
        if not number or isinstance(value, bool) or not math.isfinite(float(value)):
            raise ValueError(f"reward weight {name!r} must be a finite number, got {value!r:.80}")
    return {**defaults, **{k: float(v) for k, v in (given or {}).items()}}


def bounded_steps(steps: float, given: str, fix: str) -> int:
    """``round(steps)`` if it is at most :data:`MAX_EPISODE_STEPS`, else a ValueError naming
    the arguments ``given`` (e.g. ``"speed=1e-09, n_loops=1"``) and the ``fix`` that fits."""
    if not steps <= MAX_EPISODE_STEPS:  # also NaN
        raise ValueError(
            f"{given} give {steps:.4g} control steps per episode; at most "
            f"{MAX_EPISODE_STEPS:_} are allowed ({fix})"
        )
    return round(steps)


def round_digits(x: float, up: bool, digits: int = 4) -> float:
    """``x`` > 0 rounded up or down to ``digits`` significant digits (a bound that still
    holds when printed)."""
    scale = 10.0 ** (digits - 1 - math.floor(math.log10(x)))
    return (math.ceil if up else math.floor)(x * scale) / scale


def check_reference(reference, robot: RobotParams, rate_hz: float = CHECK_RATE_HZ) -> None:
    """Refuse a reference the nominal ``robot`` cannot run: cable tensions in [T_min, T_max]
    and winch speed/acceleration (:func:`~ucpr_gym.planning.timing.feasibility.check_feasibility`,
    the check of ``ucpr plan``). The ValueError names the speed that would fit."""
    try:
        check_feasibility(reference, robot, rate_hz=rate_hz)
    except PlanInfeasibleError as err:
        k, speed = err.speed_factor, reference.speed
        fix = (
            f"speed={round_digits(speed * k, up=False):g} or less fits"
            if k > 0
            else "no speed fits: the path leaves the static tension-feasible workspace"
        )
        raise ValueError(
            f"speed={speed:g} is more than the nominal robot can follow with planner "
            f"{reference.method!r} on path {reference.path.name!r} ({err.result.worst.describe()}"
            f"); {fix}"
        ) from None


def check_render_mode(render_mode: str | None, allowed: Sequence[str]) -> str | None:
    """``render_mode`` if it is None or one of ``allowed``."""
    if render_mode is not None and render_mode not in allowed:
        raise ValueError(f"render_mode must be None or one of {list(allowed)}, got {render_mode!r}")
    return render_mode

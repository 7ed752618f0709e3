"""Constructor-argument checks and loaders shared by the UCPR environments.

Each raises ``ValueError`` with one line naming the bad value and what is allowed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path as FsPath

import numpy as np

from ucpr_gym.params import RobotParams, default_robot, load_robot
from ucpr_gym.planning.paths import Path, load_path, paper_path

__all__ = ["check_render_mode", "load_path_arg", "load_robot_arg", "positive_int", "reward_weights"]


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


def load_path_arg(path: str | FsPath) -> Path:
    """The paper's loop (``"paper"``) or a path YAML file."""
    if path == "paper":
        return paper_path()
    if not isinstance(path, (str, FsPath)):
        raise ValueError(f"path must be 'paper', 'random' or a YAML file, got {path!r}")
    return load_path(path)


def reward_weights(
    given: Mapping[str, float] | None, defaults: Mapping[str, float]
) -> dict[str, float]:
    """``defaults`` updated with ``given`` (as floats); unknown names raise."""
    unknown = sorted(set(given or {}) - set(defaults))
    if unknown:
        raise ValueError(f"unknown reward weight(s) {unknown}; valid: {sorted(defaults)}")
    return {**defaults, **{k: float(v) for k, v in (given or {}).items()}}


def check_render_mode(render_mode: str | None, allowed: Sequence[str]) -> str | None:
    """``render_mode`` if it is None or one of ``allowed``."""
    if render_mode is not None and render_mode not in allowed:
        raise ValueError(f"render_mode must be None or one of {list(allowed)}, got {render_mode!r}")
    return render_mode

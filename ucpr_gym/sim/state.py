"""Result types of the simulator and small input validators (no pybullet)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ucpr_gym.model.kinematics import make_q
from ucpr_gym.model.state import RobotState
from ucpr_gym.params import MastParams

__all__ = [
    "Clearance",
    "ControlState",
    "SimSnapshot",
    "SimState",
    "StepEvents",
    "check_command_rows",
    "check_lengths",
    "check_mast_offsets",
    "check_substeps",
    "check_vector3",
]


@dataclass(frozen=True)
class SimState(RobotState):
    """The true state of the simulated robot at ``time_s`` (the fields of :class:`RobotState`;
    SI units, mast values are offsets Δθ_i, ΔH_i from nominal)."""

    time_s: float

    @property
    def q(self) -> np.ndarray:
        """Generalised coordinates [x, y, z, Δθ1..3, ΔH1..3]."""
        return make_q(self.p_m, self.mast_angle_rad, self.mast_height_m)


class ControlState(NamedTuple):
    """The part of :class:`SimState` a control loop reads every step (the same values):
    :meth:`UcprSim.control_state <ucpr_gym.sim.simulator.UcprSim.control_state>`."""

    time_s: float
    p_m: np.ndarray
    pulley_m: np.ndarray
    tension_n: np.ndarray
    mast_angle_rad: np.ndarray
    mast_height_m: np.ndarray


@dataclass(frozen=True)
class StepEvents:
    """What happened to the cables over the substeps of one ``step``.

    Attributes:
        slack: per cable, True if its tension was 0 in any substep.
        overload: per cable, True if its tension exceeded T_max in any substep.
        tension_min_n, tension_max_n: per cable extremes over the substeps.
    """

    slack: np.ndarray
    overload: np.ndarray
    tension_min_n: np.ndarray
    tension_max_n: np.ndarray


@dataclass(frozen=True)
class Clearance:
    """Cable-obstacle geometry at one instant.

    Attributes:
        distance_m: (3, n_obstacles) distance of each cable segment B_i→A_i to each obstacle.
        min_distance_m: (3,) per cable minimum (inf without obstacles).
        colliding: (3,) per cable, touching or crossing an obstacle.
    """

    distance_m: np.ndarray
    min_distance_m: np.ndarray
    colliding: np.ndarray


@dataclass(frozen=True)
class SimSnapshot:
    """An in-memory snapshot for :meth:`UcprSim.restore_state` (of the same instance)."""

    owner: int
    bullet_state: int
    python_state: tuple


def check_vector3(value: object, name: str, positive: bool = False) -> tuple[float, float, float]:
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be 3 numbers, got {value!r}") from None
    if arr.shape != (3,):
        raise ValueError(f"{name} must be 3 numbers, got {value!r}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()!r}")
    if positive and np.any(arr <= 0):
        raise ValueError(f"{name} must be > 0, got {arr.tolist()!r}")
    return (float(arr[0]), float(arr[1]), float(arr[2]))


def check_lengths(value: object) -> list[float]:
    """Three finite positive lengths as floats (a fast path for the per-step commands)."""
    try:
        out = [float(v) for v in value]  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise ValueError(f"length_cmd_m must be 3 numbers, got {value!r}") from None
    if len(out) != 3:
        raise ValueError(f"length_cmd_m must be 3 numbers, got {value!r}")
    for k, v in enumerate(out):
        if not (math.isfinite(v) and v > 0.0):
            raise ValueError(f"length_cmd_m[{k}] must be finite and > 0, got {v!r}")
    return out


def check_mast_offsets(value: object, name: str, mast: MastParams) -> tuple[float, float, float]:
    """Three mast offsets within the travel of ``mast`` (``name`` says angle or height)."""
    v = check_vector3(value, name)
    lo, hi = mast.angle_travel_rad if name == "mast_angle_rad" else mast.height_travel_m
    for k, x in enumerate(v):
        if not lo - 1e-12 <= x <= hi + 1e-12:
            raise ValueError(f"{name}[{k}] = {x!r} is beyond the mast travel [{lo}, {hi}]")
    return v


def check_substeps(n_substeps: object) -> int:
    if (
        isinstance(n_substeps, bool)
        or not isinstance(n_substeps, (int, np.integer))
        or n_substeps < 1
    ):
        raise ValueError(f"n_substeps must be an int >= 1, got {n_substeps!r}")
    return int(n_substeps)


def check_command_rows(length_cmds_m: object) -> list[list[float]]:
    """Rows (N >= 1, 3) of finite positive winch commands, as lists of floats."""
    arr = np.asarray(length_cmds_m, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] < 1:
        raise ValueError(f"length_cmds_m must have shape (N >= 1, 3), got {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        bad = arr[~(np.isfinite(arr) & (arr > 0))][0]
        raise ValueError(f"length commands must be finite and > 0, got {bad!r}")
    return arr.tolist()

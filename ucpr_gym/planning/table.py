"""The planned trajectory as a table: positions, velocities, accelerations, cable lengths and
the inverse-dynamics tensions with the masts at their nominal state (``ucpr plan`` output)."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ucpr_gym.model.dynamics import inverse_dynamics
from ucpr_gym.model.kinematics import cable_lengths, make_q
from ucpr_gym.params import RobotParams
from ucpr_gym.planning.reference import Reference

__all__ = ["PLAN_COLUMNS", "PlanTable", "plan_table", "write_csv"]

PLAN_COLUMNS = (
    "t",
    "x",
    "y",
    "z",
    "vx",
    "vy",
    "vz",
    "ax",
    "ay",
    "az",
    "l1",
    "l2",
    "l3",
    "T1",
    "T2",
    "T3",
)
_UNIT_SCALE = {"m": 1.0, "mm": 1000.0}


@dataclass(frozen=True)
class PlanTable:
    """Sampled reference in SI units (each array (N, 3) except ``t_s`` (N,))."""

    t_s: np.ndarray
    p_m: np.ndarray
    v_m_s: np.ndarray
    a_m_s2: np.ndarray
    lengths_m: np.ndarray
    tensions_n: np.ndarray
    j_m_s3: np.ndarray | None = None  # jerk (not a CSV column)

    def as_array(self, units: str = "m") -> np.ndarray:
        """Columns of PLAN_COLUMNS, lengths (and their rates) in ``units`` ("m" or "mm")."""
        if units not in _UNIT_SCALE:
            raise ValueError(f"units must be 'm' or 'mm', got {units!r}")
        k = _UNIT_SCALE[units]
        return np.column_stack(
            [
                self.t_s,
                k * self.p_m,
                k * self.v_m_s,
                k * self.a_m_s2,
                k * self.lengths_m,
                self.tensions_n,
            ]
        )


def plan_table(reference: Reference, robot: RobotParams, dt_s: float) -> PlanTable:
    """Sample ``reference`` every ``dt_s`` and compute lengths and tensions (masts nominal).

    Raises:
        InfeasibleTensionError: the plan needs a tension outside [T_min, T_max]; the message
            names the first samples (with their times) and cables.
    """
    t = reference.times(dt_s)
    p, v, a, j = reference.sample(t)
    q = make_q(p)
    qdd = make_q(a)
    dyn = inverse_dynamics(robot, q, qdd, times_s=t)
    return PlanTable(t, p, v, a, cable_lengths(robot, q), dyn.tensions_n, j)


def write_csv(path: Path, table: PlanTable, units: str = "m") -> None:
    """Write the table with a header row of PLAN_COLUMNS."""
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(PLAN_COLUMNS)
        writer.writerows(np.char.mod("%.9g", table.as_array(units)).tolist())

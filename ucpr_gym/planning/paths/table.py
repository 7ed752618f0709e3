"""The planned trajectory as a table: positions, velocities, accelerations, cable lengths and
the inverse-dynamics tensions with the masts at their nominal state, or moving along a mast
schedule whose set-points are then extra columns (``ucpr plan`` output)."""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from pathlib import Path

import numpy as np

from ucpr_gym.csv_stream import write_csv_chunks
from ucpr_gym.model.dynamics import inverse_dynamics
from ucpr_gym.model.kinematics import cable_lengths, make_q
from ucpr_gym.params import RobotParams
from ucpr_gym.planning.paths.reference import Reference

__all__ = ["MAST_COLUMNS", "PLAN_COLUMNS", "PlanTable", "plan_table", "write_csv"]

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
# With moving masts: absolute mast angles θ_i + Δθ_i (rad) and height offsets ΔH_i (length unit).
MAST_COLUMNS = ("theta1", "theta2", "theta3", "dH1", "dH2", "dH3")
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
    mast_angle_rad: np.ndarray | None = None  # absolute θ_i + Δθ_i, with moving masts
    mast_height_m: np.ndarray | None = None  # ΔH_i, with moving masts

    @property
    def columns(self) -> tuple[str, ...]:
        """PLAN_COLUMNS, plus MAST_COLUMNS when the masts move."""
        return PLAN_COLUMNS + (MAST_COLUMNS if self.mast_angle_rad is not None else ())

    def as_array(self, units: str = "m") -> np.ndarray:
        """Columns of :attr:`columns`, lengths (and their rates) in ``units`` ("m" or "mm")."""
        if units not in _UNIT_SCALE:
            raise ValueError(f"units must be 'm' or 'mm', got {units!r}")
        k = _UNIT_SCALE[units]
        cols = [
            self.t_s,
            k * self.p_m,
            k * self.v_m_s,
            k * self.a_m_s2,
            k * self.lengths_m,
            self.tensions_n,
        ]
        if self.mast_angle_rad is not None:
            cols += [self.mast_angle_rad, k * self.mast_height_m]
        return np.column_stack(cols)


def plan_table(reference: Reference, robot: RobotParams, dt_s: float, masts=None) -> PlanTable:
    """Sample ``reference`` every ``dt_s`` and compute lengths and tensions (masts nominal, or
    moving along ``masts``: a callable ``t -> MastMotion`` on the reference's clock).

    Raises:
        InfeasibleTensionError: the plan needs a tension outside [T_min, T_max]; the message
            names the first samples (with their times) and cables.
    """
    t = reference.times(dt_s)
    p, v, a, j = reference.sample(t)
    if masts is None:
        q = make_q(p)
        qdd = make_q(a)
        dyn = inverse_dynamics(robot, q, qdd, times_s=t)
        return PlanTable(t, p, v, a, cable_lengths(robot, q), dyn.tensions_n, j)
    m = masts(t)
    q = make_q(p, m.angle_rad, m.height_m)
    qdd = make_q(a, m.angle_acc_rad_s2, m.height_acc_m_s2)
    dyn = inverse_dynamics(robot, q, qdd, times_s=t)
    theta = np.asarray(robot.mast_angles_rad) + m.angle_rad
    return PlanTable(t, p, v, a, cable_lengths(robot, q), dyn.tensions_n, j, theta, m.height_m)


def write_csv(path: Path, table: PlanTable, units: str = "m") -> None:
    """Write the table with a header row of its :attr:`PlanTable.columns` (streamed in chunks,
    so memory stays flat)."""

    def rows(s: slice) -> np.ndarray:
        cut = {f.name: getattr(table, f.name) for f in fields(table)}
        return replace(table, **{k: v[s] for k, v in cut.items() if v is not None}).as_array(units)

    rows(slice(0, 0))  # a bad ``units`` fails before the file is opened
    # "\r\n" as csv.writer wrote it before streaming
    write_csv_chunks(path, table.columns, len(table.t_s), rows, newline="\r\n")

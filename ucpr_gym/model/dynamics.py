"""Lagrange dynamics of the UCPR (paper eq. 9-19) and inverse dynamics.

``M q̈ + G = −Jᵀ T + Q_act`` with ``M = diag(m_e, m_e, m_e, I_θ, I_θ, I_θ, m_c, m_c, m_c)``,
``G = [0, 0, m_e g, 0, 0, 0, m_c g, m_c g, m_c g]`` and J the 3x9 Jacobian of the cable lengths.
``Q_act`` holds the mast actuator efforts (zero in the x, y, z rows): the gear-drive torques about
the base axis (N·m) and the cylinder forces (N).

The end-effector rows give ``m_e (p̈ + g e_z) = Σ T_i u_i``: three equations for the three
tensions, so they are unique (a 3x3 solve). Cables can only pull: samples whose tensions leave
[T_min, T_max] are reported by :func:`tension_feasibility` and make :func:`inverse_dynamics`
raise :class:`InfeasibleTensionError` — tensions outside the range are never returned.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ucpr_gym.model.kinematics import NQ, jacobian, unit_vectors
from ucpr_gym.params import RobotParams

__all__ = [
    "DynamicsResult",
    "FeasibilityReport",
    "InfeasibleTensionError",
    "gravity_vector",
    "inverse_dynamics",
    "mass_matrix",
    "solve_tensions",
    "tension_feasibility",
]


def mass_matrix(robot: RobotParams) -> np.ndarray:
    """M of eq. 19 (9x9, constant)."""
    me, mc, it = robot.end_effector_mass_kg, robot.mast_mass_kg, robot.mast_inertia_kg_m2
    return np.diag([me, me, me, it, it, it, mc, mc, mc])


def gravity_vector(robot: RobotParams) -> np.ndarray:
    """G of eq. 19 (9,)."""
    g = robot.gravity_m_s2
    me_g, mc_g = robot.end_effector_mass_kg * g, robot.mast_mass_kg * g
    return np.array([0, 0, me_g, 0, 0, 0, mc_g, mc_g, mc_g])


def _broadcast_q(q: np.ndarray, qdd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    q = np.asarray(q, dtype=float)
    qdd = np.asarray(qdd, dtype=float)
    for name, arr in (("q", q), ("qdd", qdd)):
        if arr.shape[-1:] != (NQ,):
            raise ValueError(f"{name} must have shape (..., 9), got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} contains non-finite values")
    shape = np.broadcast_shapes(q.shape, qdd.shape)
    return np.broadcast_to(q, shape), np.broadcast_to(qdd, shape)


def solve_tensions(robot: RobotParams, q: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """Raw tensions from the end-effector rows, ``Σ T_i u_i = m_e (p̈ + g e_z)``, shape (..., 3).

    The raw solution may be negative (a cable that would have to push); use
    :func:`inverse_dynamics` for checked values.
    """
    q, qdd = _broadcast_q(q, qdd)
    u = unit_vectors(robot, q)  # (..., cable, xyz)
    rhs = robot.end_effector_mass_kg * qdd[..., :3]
    rhs = rhs + np.array([0.0, 0.0, robot.end_effector_mass_kg * robot.gravity_m_s2])
    # Columns of the 3x3 matrix are the unit vectors: U^T T = rhs.
    return np.linalg.solve(np.swapaxes(u, -1, -2), rhs[..., None])[..., 0]


@dataclass(frozen=True)
class FeasibilityReport:
    """Where raw tensions leave [T_min, T_max].

    Attributes:
        feasible: True where all three tensions are inside the range, shape (...).
        margin_n: min over cables of min(T − T_min, T_max − T); negative = infeasible.
        violations: (sample index, cable 1..3, tension N, bound N) for each violation,
            at most ``max_listed`` of them.
        n_violations: total number of (sample, cable) violations.
    """

    feasible: np.ndarray
    margin_n: np.ndarray
    violations: tuple[tuple[tuple[int, ...], int, float, float], ...]
    n_violations: int

    @property
    def all_feasible(self) -> bool:
        return bool(np.all(self.feasible))

    def describe(self, times_s: np.ndarray | None = None) -> str:
        """One line naming the first violations (with times when given)."""
        if self.n_violations == 0:
            return "all tensions within limits"
        parts = []
        for idx, cable, value, bound in self.violations[:3]:
            when = f"t={float(np.asarray(times_s)[idx]):.3f} s" if times_s is not None else f"{idx}"
            kind = "below T_min" if value < bound else "above T_max"
            parts.append(
                f"cable {cable} at {when}: T={value:.3f} N {kind}={bound:g} N "
                f"(by {abs(value - bound):.3f} N)"
            )
        more = f" (+{self.n_violations - 3} more)" if self.n_violations > 3 else ""
        return "; ".join(parts) + more


class InfeasibleTensionError(ValueError):
    """A requested motion needs a cable to push (or to exceed T_max)."""

    def __init__(self, report: FeasibilityReport, times_s: np.ndarray | None = None):
        self.report = report
        super().__init__(
            f"infeasible cable tension at {report.n_violations} sample(s): "
            f"{report.describe(times_s)}"
        )


def tension_feasibility(
    robot: RobotParams, tensions_n: np.ndarray, max_listed: int = 20
) -> FeasibilityReport:
    """Check raw tensions (..., 3) against the cable's [T_min, T_max]."""
    t = np.asarray(tensions_n, dtype=float)
    lo, hi = robot.cable.tension_min_n, robot.cable.tension_max_n
    margin = np.minimum(t - lo, hi - t)
    bad = margin < 0
    listed = []
    for k in np.argwhere(bad)[:max_listed]:
        idx, cable = tuple(int(v) for v in k[:-1]), int(k[-1])
        value = float(t[(*idx, cable)])
        listed.append((idx, cable + 1, value, lo if value < lo else hi))
    return FeasibilityReport(
        feasible=~np.any(bad, axis=-1),
        margin_n=margin.min(axis=-1),
        violations=tuple(listed),
        n_violations=int(bad.sum()),
    )


@dataclass(frozen=True)
class DynamicsResult:
    """Inverse dynamics over a batch of samples.

    Attributes:
        tensions_n: cable tensions T_i, shape (..., 3), inside [T_min, T_max].
        mast_torques_n_m: gear-drive torques about the base axis, shape (..., 3).
        mast_forces_n: cylinder forces (upward on the pulley), shape (..., 3).
        margin_n: tension margin to the nearest limit, shape (...).
    """

    tensions_n: np.ndarray
    mast_torques_n_m: np.ndarray
    mast_forces_n: np.ndarray
    margin_n: np.ndarray


def inverse_dynamics(
    robot: RobotParams,
    q: np.ndarray,
    qdd: np.ndarray,
    qd: np.ndarray | None = None,
    times_s: np.ndarray | None = None,
) -> DynamicsResult:
    """Cable tensions and mast efforts that produce q̈ at q (eq. 19), vectorised.

    ``Q_act = M q̈ + G + Jᵀ T`` (mast rows). The model has no velocity-dependent terms (M is
    constant), so ``qd`` is accepted for interface completeness and only validated.

    Args:
        q, qdd: shape (..., 9) (broadcast together).
        qd: optional velocities (..., 9), checked for shape and finiteness.
        times_s: optional sample times, used only to name infeasible samples in the error.

    Raises:
        InfeasibleTensionError: a tension below T_min or above T_max; the error's ``report``
            lists which samples and cables, and by how much.
    """
    q, qdd = _broadcast_q(q, qdd)
    if qd is not None:
        _broadcast_q(q, np.asarray(qd, dtype=float))
    tensions = solve_tensions(robot, q, qdd)
    report = tension_feasibility(robot, tensions)
    if not report.all_feasible:
        raise InfeasibleTensionError(report, times_s)
    jac = jacobian(robot, q)
    q_act = qdd @ mass_matrix(robot) + gravity_vector(robot)
    q_act = q_act + np.einsum("...ij,...i->...j", jac, tensions)
    return DynamicsResult(
        tensions_n=tensions,
        mast_torques_n_m=q_act[..., 3:6],
        mast_forces_n=q_act[..., 6:9],
        margin_n=report.margin_n,
    )

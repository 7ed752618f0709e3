"""Tension-feasible (static) workspace: where the hanging end-effector can rest.

A pose is statically feasible when the three tensions that hold m_e against gravity are all in
[T_min, T_max]; the margin is the distance (N) of the tightest cable to its nearest limit.
"""

from __future__ import annotations

import numpy as np

from ucpr_gym.model.dynamics import solve_tensions
from ucpr_gym.model.kinematics import NQ, make_q
from ucpr_gym.params import RobotParams

__all__ = ["feasibility_margin", "is_feasible", "sample_feasible_positions", "static_tensions"]


def static_tensions(robot: RobotParams, q: np.ndarray) -> np.ndarray:
    """Raw static tensions (..., 3) at poses q (..., 9); may be negative outside the workspace."""
    q = np.asarray(q, dtype=float)
    return solve_tensions(robot, q, np.zeros(q.shape[:-1] + (NQ,)))


def feasibility_margin(robot: RobotParams, q: np.ndarray) -> np.ndarray:
    """min_i min(T_i − T_min, T_max − T_i) in N, shape (...); ≥ 0 means feasible.

    Poses where the cables are (nearly) coplanar give a singular solve and the margin −inf.
    """
    q = np.asarray(q, dtype=float)
    with np.errstate(all="ignore"):
        try:
            t = static_tensions(robot, q)
        except np.linalg.LinAlgError:
            t = np.stack(
                [
                    static_tensions(robot, qk) if _solvable(robot, qk) else np.full(3, -np.inf)
                    for qk in q.reshape(-1, NQ)
                ]
            )
            t = t.reshape(q.shape[:-1] + (3,))
    c = robot.cable
    margin = np.minimum(t - c.tension_min_n, c.tension_max_n - t).min(axis=-1)
    return np.where(np.isfinite(margin), margin, -np.inf)


def _solvable(robot: RobotParams, q: np.ndarray) -> bool:
    try:
        static_tensions(robot, q)
    except np.linalg.LinAlgError:
        return False
    return True


def is_feasible(robot: RobotParams, q: np.ndarray, margin_n: float = 0.0) -> np.ndarray:
    """True where the static margin is at least ``margin_n``."""
    return feasibility_margin(robot, q) >= margin_n


def sample_feasible_positions(
    robot: RobotParams,
    rng: np.random.Generator,
    n: int,
    z_range_m: tuple[float, float] = (0.15, 0.35),
    margin_n: float = 2.0,
    max_tries: int = 100,
) -> np.ndarray:
    """``n`` random end-effector positions (masts nominal) with static margin ≥ ``margin_n``.

    Rejection sampling in the cylinder of radius R − r over ``z_range_m``.
    """
    if n < 0:
        raise ValueError(f"n must be >= 0, got {n}")
    rad = robot.base_radius_m - robot.platform_radius_m
    out: list[np.ndarray] = []
    have = 0
    for _ in range(max_tries):
        m = max(4 * (n - have), 16)
        rho = rad * np.sqrt(rng.uniform(0, 1, m))
        phi = rng.uniform(0, 2 * np.pi, m)
        p = np.column_stack([rho * np.cos(phi), rho * np.sin(phi), rng.uniform(*z_range_m, m)])
        ok = p[is_feasible(robot, make_q(p), margin_n)]
        out.append(ok)
        have += len(ok)
        if have >= n:
            return np.concatenate(out)[:n]
    raise ValueError(
        f"could not find {n} feasible positions with margin {margin_n} N in z range {z_range_m}"
    )

"""Static equilibrium of the hanging end-effector on elastic cables of given rest lengths.

With rest lengths L0_i the cables pull ``T_i = EA·(L_i − L0_i)/L0_i`` (zero when slack), and
the end-effector rests where ``Σ T_i u_i = m_e g e_z``. This is where a robot settles when its
winches hold a command computed with *other* (nominal) parameters — the sag a controller has to
correct.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import fsolve

from ucpr_gym.laws.cable import cable_tension_n, stretched_length_m
from ucpr_gym.model.kinematics import cable_vectors, forward_kinematics, make_q
from ucpr_gym.model.workspace import static_tensions
from ucpr_gym.params import RobotParams

__all__ = ["elastic_tensions", "equilibrium_position"]


def elastic_tensions(robot: RobotParams, q: np.ndarray, rest_lengths_m: np.ndarray) -> np.ndarray:
    """Static cable-law tensions max(0, EA (L − L0)/L0) at poses q (..., 9), shape (..., 3)."""
    length = np.linalg.norm(cable_vectors(robot, q), axis=-1)
    return cable_tension_n(length, rest_lengths_m, 0.0, robot.cable.stiffness_ea_n, 0.0)


def equilibrium_position(
    robot: RobotParams,
    rest_lengths_m: np.ndarray,
    p_guess_m: np.ndarray,
    mast_angle_rad: np.ndarray | None = None,
    mast_height_m: np.ndarray | None = None,
) -> np.ndarray:
    """The end-effector position (3,) where the elastic cables hold the weight.

    Stiff cables stretch by a fraction of a millimetre, far less than a mast calibration
    error moves the pulleys, so the search starts from the pose whose geometric cable lengths
    are the rest lengths stretched by the static tensions at ``p_guess_m``: all cables taut.

    Raises:
        ValueError: non-positive rest lengths, or no equilibrium with all cables taut near
            ``p_guess_m`` (residual above 1e-7 of the weight).
    """
    l0 = np.asarray(rest_lengths_m, dtype=float).reshape(3)
    if not np.all(np.isfinite(l0)) or np.any(l0 <= 0):
        raise ValueError(f"rest lengths must be finite and > 0, got {l0.tolist()}")
    weight = np.array([0.0, 0.0, robot.end_effector_mass_kg * robot.gravity_m_s2])

    def residual(p: np.ndarray) -> np.ndarray:
        q = make_q(p, mast_angle_rad, mast_height_m)
        d = cable_vectors(robot, q)
        u = d / np.linalg.norm(d, axis=-1, keepdims=True)
        return elastic_tensions(robot, q, l0) @ u - weight

    guess = np.asarray(p_guess_m, dtype=float)
    t_guess = static_tensions(robot, make_q(guess, mast_angle_rad, mast_height_m))
    stretched = stretched_length_m(l0, np.clip(t_guess, 0.0, None), robot.cable.stiffness_ea_n)
    try:
        guess = forward_kinematics(robot, stretched, mast_angle_rad, mast_height_m)
    except ValueError:
        pass  # keep the caller's guess
    p, _, _, msg = fsolve(residual, guess, xtol=1e-13, full_output=True)
    tol_n = 1e-7 * max(1.0, float(weight[2]))
    if np.abs(residual(p)).max() > tol_n:
        p = _newton_polish(residual, p)
    res = np.abs(residual(p)).max()
    tensions = elastic_tensions(robot, make_q(p, mast_angle_rad, mast_height_m), l0)
    if res > tol_n or np.any(tensions <= 0):
        raise ValueError(
            f"no taut static equilibrium for rest lengths {l0.tolist()} m near "
            f"{np.asarray(p_guess_m).tolist()} (residual {res:.3g} N: {msg})"
        )
    return p


def _newton_polish(residual, p: np.ndarray, steps: int = 4, h_m: float = 1e-7) -> np.ndarray:
    """A few Newton steps with a central-difference Jacobian after ``fsolve``: with stiff
    cables (k = EA/L ~ 1e5 N/m) fsolve's forward-difference Jacobian can stop it ("converged")
    with a residual of ~1e-5 N, i.e. 1e-10 m from the equilibrium; Newton removes that."""
    best, best_res = p, np.abs(residual(p)).max()
    for _ in range(steps):
        jac = np.empty((3, 3))
        for j in range(3):
            dp = np.zeros(3)
            dp[j] = h_m
            jac[:, j] = (residual(best + dp) - residual(best - dp)) / (2 * h_m)
        try:
            cand = best - np.linalg.solve(jac, residual(best))
        except np.linalg.LinAlgError:
            break
        cand_res = np.abs(residual(cand)).max()
        if not cand_res < best_res:
            break
        best, best_res = cand, cand_res
    return best

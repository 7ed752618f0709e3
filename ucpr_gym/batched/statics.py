"""Static equilibria of many robots at once (Newton's method on the cable law).

:func:`equilibrium_positions` solves ``Σ_i T_i u_i = m_e g e_z`` for the end-effector
positions of M robots with the tensions of :func:`ucpr_gym.laws.cable_tension_n` (at rest),
as :func:`ucpr_gym.model.statics.equilibrium_position` does for one robot with a general
solver; ``tests/batched/test_vector_physics.py`` checks both agree to 1e-12 m. A robot whose Newton
iteration does not converge with all cables taut is reported so the caller can fall back to
the general solver.
"""

from __future__ import annotations

import numpy as np

from ucpr_gym.laws import cable_tension_n

__all__ = ["equilibrium_positions"]


def equilibrium_positions(
    pulley_minus_offset_m: np.ndarray,
    rest_length_m: np.ndarray,
    stiffness_ea_n: np.ndarray,
    weight_n: np.ndarray,
    guess_m: np.ndarray,
    iterations: int = 30,
) -> tuple[np.ndarray, np.ndarray]:
    """End-effector positions (M, 3) where the elastic cables hold the weight.

    Args:
        pulley_minus_offset_m: A_i − r_Bi (M, cable, xyz): pulley minus attachment offset.
        rest_length_m: rest lengths L0 (M, 3).
        stiffness_ea_n: EA (M, 1).
        weight_n: m_e·g (M,).
        guess_m: start of the iteration (M, 3), near the equilibrium with all cables taut.

    Returns:
        The positions and, per robot, whether the iteration converged with all cables taut.
    """
    aoff = np.asarray(pulley_minus_offset_m, dtype=float)
    rest = np.asarray(rest_length_m, dtype=float)
    p = np.array(guess_m, dtype=float)
    weight = np.zeros_like(p)
    weight[:, 2] = weight_n
    # A tiny stiffness keeps the Jacobian invertible where every cable is slack (such a
    # robot is reported as not converged); it does not move the converged answer.
    eye = np.eye(3)
    with np.errstate(all="ignore"):
        return _iterate(aoff, rest, stiffness_ea_n, weight, weight_n, p, eye, iterations)


def _iterate(aoff, rest, stiffness_ea_n, weight, weight_n, p, eye, iterations):
    for _ in range(iterations):
        d = aoff - p[:, None, :]
        length = np.sqrt(np.vecdot(d, d))
        u = d / length[..., None]
        t = cable_tension_n(length, rest, 0.0, stiffness_ea_n, 0.0)
        residual = np.einsum("mi,mij->mj", t, u) - weight
        slope = np.where(length > rest, stiffness_ea_n / rest, 0.0)  # dT/dL
        # ∂(T u)/∂p = −(dT/dL − T/L) u uᵀ − (T/L) I, summed over the cables
        jac = -np.einsum("mi,mij,mik->mjk", slope - t / length, u, u)
        jac -= ((t / length).sum(axis=1) + 1e-6)[:, None, None] * eye
        step = np.linalg.solve(jac, -residual[..., None])[..., 0]
        finite = np.isfinite(step)
        p += np.where(finite, step, np.nan)
        if not finite.any() or np.abs(step[finite]).max() < 1e-15:
            break
    d = aoff - p[:, None, :]
    length = np.sqrt(np.vecdot(d, d))
    t = cable_tension_n(length, rest, 0.0, stiffness_ea_n, 0.0)
    residual = np.einsum("mi,mij->mj", t, d / length[..., None]) - weight
    ok = (
        np.all(t > 0, axis=1)
        & np.all(np.isfinite(p), axis=1)
        & (np.abs(residual).max(axis=1) <= 1e-9 * np.maximum(1.0, weight_n))
    )
    return p, ok

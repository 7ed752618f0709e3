"""The elastic unilateral cable law and the pre-stretch of a rest length (vectorised).

A cable of rest length L0, axial stiffness EA and damping c pulls with
``T = max(0, EA·(L − L0)/L0 + c·dL/dt)`` while taut (L > L0) and with ``T = 0`` while slack
(L ≤ L0): a slack rope does not pull even while its damper term would. Under a tension T the
rope stretches to ``L = L0·(1 + T/EA)``, so the rest length that stretches to L under T is the
pre-stretch ``L0 = L/(1 + T/EA)`` (docs/physics.md §4 and §5).

Every argument may be a scalar or an array; the results broadcast over any leading batch
shape (parameters may differ per robot in a batch).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "cable_length_rate_m_s",
    "cable_tension_n",
    "prestretched_rest_length_m",
    "prestretched_rest_length_rate_m_s",
    "stretched_length_m",
]


def cable_tension_n(
    length_m: ArrayLike,
    rest_length_m: ArrayLike,
    length_rate_m_s: ArrayLike,
    stiffness_ea_n: ArrayLike,
    damping_n_s_m: ArrayLike,
) -> np.ndarray:
    """Cable tension ``max(0, EA·(L − L0)/L0 + c·L̇)`` where L > L0, exactly 0 where L ≤ L0.

    Args:
        length_m: geometric cable length L.
        rest_length_m: rest length L0 (> 0).
        length_rate_m_s: dL/dt.
        stiffness_ea_n: axial stiffness EA.
        damping_n_s_m: damping c.

    Returns:
        The tensions, broadcast shape of the arguments (a float64 array).
    """
    length = np.asarray(length_m, dtype=float)
    rest = np.asarray(rest_length_m, dtype=float)
    # Same operation order as the unrolled substep loop, so both agree to the last bit.
    t = stiffness_ea_n * (length - rest) / rest + damping_n_s_m * np.asarray(length_rate_m_s)
    return np.where(length > rest, np.maximum(t, 0.0), 0.0)


def cable_length_rate_m_s(
    cable_vector_m: ArrayLike,
    pulley_velocity_m_s: ArrayLike,
    end_effector_velocity_m_s: ArrayLike,
) -> np.ndarray:
    """Rate of a cable's length ``L̇ = u·(Ȧ − Ḃ)`` for the cable vector ``A − B`` (..., 3).

    Args:
        cable_vector_m: A − B from the attachment B to the pulley A (..., 3).
        pulley_velocity_m_s: Ȧ (..., 3).
        end_effector_velocity_m_s: Ḃ (..., 3) (the attachment moves with the end-effector).

    Returns:
        L̇, shape (...).
    """
    d = np.asarray(cable_vector_m, dtype=float)
    rel = np.asarray(pulley_velocity_m_s, dtype=float) - np.asarray(end_effector_velocity_m_s)
    dot = d[..., 0] * rel[..., 0] + d[..., 1] * rel[..., 1] + d[..., 2] * rel[..., 2]
    return dot / np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2])


def prestretched_rest_length_m(
    length_m: ArrayLike, tension_n: ArrayLike, stiffness_ea_n: ArrayLike
) -> np.ndarray:
    """The rest length ``L0 = L/(1 + T/EA)`` that stretches to L under the tension T."""
    return np.asarray(length_m, dtype=float) / (1.0 + np.asarray(tension_n) / stiffness_ea_n)


def prestretched_rest_length_rate_m_s(
    length_m: ArrayLike,
    length_rate_m_s: ArrayLike,
    tension_n: ArrayLike,
    tension_rate_n_s: ArrayLike,
    stiffness_ea_n: ArrayLike,
) -> np.ndarray:
    """The time derivative of the pre-stretch, ``dL0/dt = (L̇·s − L·Ṫ/EA)/s²`` with
    ``s = 1 + T/EA`` (what a winch-lag compensation ``c = L0 + τ·dL0/dt`` needs)."""
    s = 1.0 + np.asarray(tension_n, dtype=float) / stiffness_ea_n
    length = np.asarray(length_m, dtype=float)
    ea = stiffness_ea_n
    return (np.asarray(length_rate_m_s) * s - length * np.asarray(tension_rate_n_s) / ea) / s**2


def stretched_length_m(
    rest_length_m: ArrayLike, tension_n: ArrayLike, stiffness_ea_n: ArrayLike
) -> np.ndarray:
    """The length ``L = L0·(1 + T/EA)`` a rest length L0 stretches to under the tension T
    (the inverse of :func:`prestretched_rest_length_m`)."""
    return np.asarray(rest_length_m, dtype=float) * (1.0 + np.asarray(tension_n) / stiffness_ea_n)

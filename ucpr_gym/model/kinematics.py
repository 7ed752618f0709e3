"""Inverse and forward kinematics and the 3x9 Jacobian of the UCPR (paper eq. 1-8).

Generalised coordinates ``q = [x, y, z, Δθ1, Δθ2, Δθ3, ΔH1, ΔH2, ΔH3]`` (m, rad, m).
Every function is vectorised over a leading batch of poses: ``q`` has shape (..., 9) and
results carry the same leading shape.

- Cable exit point (pulley) of mast i: ``A_i = [R cos(θ_i+Δθ_i), R sin(θ_i+Δθ_i), H_i+ΔH_i]``.
- Attachment point on the end-effector (translation only, eq. 1):
  ``B_i = P + [r cos θ_i, r sin θ_i, h]`` (eq. 3; fixed to the end-effector, it does not turn
  with the mast).
- Cable vector ``l_i = A_i − B_i`` (eq. 5), length ``|l_i|`` (eq. 6), unit ``u_i = l_i/|l_i|``
  (from the end-effector towards the pulley).
- Jacobian ``J = ∂|l|/∂q`` (eq. 7-8), so that ``dl/dt = J q̇``.
"""

from __future__ import annotations

import numpy as np

from ucpr_gym.params import RobotParams

__all__ = [
    "NQ",
    "anchor_points",
    "attachment_points",
    "cable_lengths",
    "cable_vectors",
    "forward_kinematics",
    "jacobian",
    "make_q",
    "mast_partials",
]

NQ = 9


def _as_q(q: np.ndarray) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if q.shape[-1:] != (NQ,):
        raise ValueError(f"q must have shape (..., 9), got {q.shape}")
    return q


def make_q(
    p_m: np.ndarray,
    mast_angle_rad: np.ndarray | None = None,
    mast_height_m: np.ndarray | None = None,
) -> np.ndarray:
    """Stack end-effector positions (..., 3) and mast offsets (..., 3) into q (..., 9).

    Missing mast offsets are zero (the masts at their nominal state).
    """
    p_m = np.asarray(p_m, dtype=float)
    if p_m.shape[-1:] != (3,):
        raise ValueError(f"positions must have shape (..., 3), got {p_m.shape}")
    shape = p_m.shape[:-1]
    dth = (
        np.zeros((*shape, 3))
        if mast_angle_rad is None
        else np.broadcast_to(mast_angle_rad, (*shape, 3))
    )
    dh = (
        np.zeros((*shape, 3))
        if mast_height_m is None
        else np.broadcast_to(mast_height_m, (*shape, 3))
    )
    return np.concatenate([p_m, dth, dh], axis=-1)


def anchor_points(robot: RobotParams, q: np.ndarray) -> np.ndarray:
    """Pulley positions A_i (eq. 4 with the mast offsets), shape (..., 3, 3): [mast, xyz]."""
    q = _as_q(q)
    ang = np.asarray(robot.mast_angles_rad) + q[..., 3:6]
    r = robot.base_radius_m
    return np.stack(
        [r * np.cos(ang), r * np.sin(ang), np.asarray(robot.mast_heights_m) + q[..., 6:9]],
        axis=-1,
    )


def attachment_offsets(robot: RobotParams) -> np.ndarray:
    """r_Bi of eq. 3 (in the end-effector frame = world orientation), shape (3, 3)."""
    th = np.asarray(robot.mast_angles_rad)
    rr = robot.platform_radius_m
    return np.stack(
        [rr * np.cos(th), rr * np.sin(th), np.full(3, robot.platform_offset_m)], axis=-1
    )


def attachment_points(robot: RobotParams, p_m: np.ndarray) -> np.ndarray:
    """Attachment points B_i on the end-effector, shape (..., 3, 3)."""
    p_m = np.asarray(p_m, dtype=float)
    return p_m[..., None, :] + attachment_offsets(robot)


def cable_vectors(robot: RobotParams, q: np.ndarray) -> np.ndarray:
    """Cable vectors l_i = A_i − B_i (eq. 5), shape (..., 3, 3)."""
    q = _as_q(q)
    return anchor_points(robot, q) - attachment_points(robot, q[..., :3])


def cable_lengths(robot: RobotParams, q: np.ndarray) -> np.ndarray:
    """Cable lengths |l_i| (eq. 6), shape (..., 3)."""
    return np.linalg.norm(cable_vectors(robot, q), axis=-1)


def unit_vectors(robot: RobotParams, q: np.ndarray) -> np.ndarray:
    """Unit cable directions u_i from B_i towards A_i, shape (..., 3, 3)."""
    lv = cable_vectors(robot, q)
    return lv / np.linalg.norm(lv, axis=-1, keepdims=True)


def _length_partials(
    robot: RobotParams, q: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """|l_i| (..., 3), u_i (..., 3, 3) and ∂|l_i|/∂Δθ_i (..., 3), from one evaluation of the
    cable vectors (eq. 5, 6, 8)."""
    lv = cable_vectors(robot, q)
    length = np.linalg.norm(lv, axis=-1)
    u = lv / length[..., None]
    ang = np.asarray(robot.mast_angles_rad) + q[..., 3:6]
    r = robot.base_radius_m
    d_theta = r * (-np.sin(ang) * u[..., 0] + np.cos(ang) * u[..., 1])
    return length, u, d_theta


def jacobian(robot: RobotParams, q: np.ndarray) -> np.ndarray:
    """Analytic Jacobian J = ∂|l|/∂q (eq. 8), shape (..., 3, 9).

    ∂l_i/∂p = −u_iᵀ; ∂l_i/∂Δθ_i = u_i · R[−sin(θ_i+Δθ_i), cos(θ_i+Δθ_i), 0];
    ∂l_i/∂ΔH_i = u_i,z; cable i does not depend on the other masts.
    """
    q = _as_q(q)
    _, u, d_theta = _length_partials(robot, q)
    jac = np.zeros((*q.shape[:-1], 3, NQ))
    jac[..., :, 0:3] = -u
    idx = np.arange(3)
    jac[..., idx, 3 + idx] = d_theta
    jac[..., idx, 6 + idx] = u[..., 2]
    return jac


def mast_partials(robot: RobotParams, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cable lengths |l_i| and the mast entries of the Jacobian (eq. 8): ∂|l_i|/∂Δθ_i and
    ∂|l_i|/∂ΔH_i, each (..., 3), equal to :func:`cable_lengths` and ``jacobian(q)[..., i,
    3 + i]``, ``[..., i, 6 + i]``, from one evaluation of the cable vectors (what an online
    mast calibration needs each control step, without the 3 × 9 matrix)."""
    length, u, d_theta = _length_partials(robot, _as_q(q))
    return length, d_theta, u[..., 2]


def forward_kinematics(
    robot: RobotParams,
    lengths_m: np.ndarray,
    mast_angle_rad: np.ndarray | None = None,
    mast_height_m: np.ndarray | None = None,
) -> np.ndarray:
    """End-effector position from cable lengths and mast state (trilateration).

    P lies on three spheres of radius l_i around C_i = A_i − r_Bi. Of the two mirror solutions
    the one below the plane of the C_i is returned (the hanging configuration).

    Args:
        lengths_m: cable lengths, shape (..., 3).
        mast_angle_rad: Δθ offsets, broadcastable to (..., 3); default zeros.
        mast_height_m: ΔH offsets, broadcastable to (..., 3); default zeros.

    Returns:
        Positions, shape (..., 3).

    Raises:
        ValueError: where the three spheres do not meet (no pose has these lengths).
    """
    lengths_m = np.asarray(lengths_m, dtype=float)
    if lengths_m.shape[-1:] != (3,):
        raise ValueError(f"lengths_m must have shape (..., 3), got {lengths_m.shape}")
    if not np.all(np.isfinite(lengths_m)) or np.any(lengths_m <= 0):
        raise ValueError(f"cable lengths must be finite and > 0, got {lengths_m}")
    shape = lengths_m.shape[:-1]
    q = make_q(np.zeros((*shape, 3)), mast_angle_rad, mast_height_m)
    c = anchor_points(robot, q) - attachment_offsets(robot)  # (..., 3, 3)
    c0, c1, c2 = c[..., 0, :], c[..., 1, :], c[..., 2, :]
    l0, l1, l2 = lengths_m[..., 0], lengths_m[..., 1], lengths_m[..., 2]
    ex = c1 - c0
    d = np.linalg.norm(ex, axis=-1)
    ex = ex / d[..., None]
    t2 = c2 - c0
    i = np.sum(ex * t2, axis=-1)
    ey = t2 - i[..., None] * ex
    ey = ey / np.linalg.norm(ey, axis=-1, keepdims=True)
    ez = np.cross(ex, ey)
    # Choose ez pointing up so that "minus" is the hanging solution.
    flip = np.where(ez[..., 2] < 0, -1.0, 1.0)
    ez = ez * flip[..., None]
    j = np.sum(ey * t2, axis=-1)
    x = (l0**2 - l1**2 + d**2) / (2 * d)
    y = (l0**2 - l2**2 + i**2 + j**2) / (2 * j) - (i / j) * x
    z2 = l0**2 - x**2 - y**2
    tol = 1e-12 * np.maximum(l0**2, 1.0)
    bad = z2 < -tol
    if np.any(bad):
        where = np.argwhere(np.atleast_1d(bad))[:5].tolist()
        raise ValueError(
            "forward kinematics: no pose has these cable lengths (the spheres do not meet) at "
            f"sample(s) {where}; lengths_m = {lengths_m[bad][:5].tolist()}"
        )
    z = np.sqrt(np.clip(z2, 0.0, None))
    return c0 + x[..., None] * ex + y[..., None] * ey - z[..., None] * ez

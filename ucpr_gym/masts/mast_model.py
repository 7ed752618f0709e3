"""What both mast planners plan with: the nominal model of the masts and their shared set-up.

Conventions: a mast configuration is ``m = [Δθ1..3, ΔH1..3]`` (rad, m), offsets from nominal
in the *model's* coordinates. :func:`mast_ramp` is a set-point's move from rest,
:func:`pulleys` and :func:`mast_tensions` the pulley positions and cable tensions of mast
configurations; :class:`MastPlannerBase` holds what :class:`~ucpr_gym.masts.planner.MastPlanner`
and :class:`~ucpr_gym.masts.route.MastRoutePlanner` are built from.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ucpr_gym.geometry import Obstacle
from ucpr_gym.laws.mast_limits import MastLimits
from ucpr_gym.model.dynamics import solve_tensions
from ucpr_gym.model.kinematics import anchor_points, attachment_offsets, make_q
from ucpr_gym.params import RobotParams
from ucpr_gym.settings import ActuatorParams

__all__ = ["MastPlannerBase", "mast_ramp", "mast_tensions", "pulleys"]


def mast_ramp(
    start: np.ndarray, target: np.ndarray, tau_s: np.ndarray, rate: np.ndarray, accel: np.ndarray
) -> np.ndarray:
    """Positions at times ``tau_s`` (k,) of rest-to-target moves (trapezoidal: accelerate,
    cruise at ``rate``; decelerating into the target is neglected), broadcast over the
    leading shape of ``start``/``target`` (..., n): result (..., k, n)."""
    delta = np.asarray(target, float) - np.asarray(start, float)
    tau = np.asarray(tau_s, float)[:, None]
    t_acc = rate / accel
    dist = np.where(tau < t_acc, 0.5 * accel * tau**2, rate * tau - 0.5 * rate * t_acc)
    moved = np.minimum(np.abs(delta)[..., None, :], dist)
    return np.asarray(start, float)[..., None, :] + np.sign(delta)[..., None, :] * moved


def pulleys(robot: RobotParams, masts: np.ndarray) -> np.ndarray:
    """Pulley positions (..., 3, 3) for mast configurations (..., 6)."""
    m = np.asarray(masts, dtype=float)
    q = make_q(np.zeros((*m.shape[:-1], 3)), m[..., :3], m[..., 3:])
    return anchor_points(robot, q)


def mast_tensions(
    robot: RobotParams, p_m: np.ndarray, a_m_s2: np.ndarray, masts: np.ndarray
) -> np.ndarray:
    """Cable tensions (..., 3) of mast configurations ``masts`` (..., 6) with the end effector
    at ``p_m`` accelerating at ``a_m_s2`` (both broadcast to (..., 3); masts at rest)."""
    q = make_q(np.broadcast_to(p_m, (*masts.shape[:-1], 3)), masts[..., :3], masts[..., 3:])
    qdd = np.zeros_like(q)
    qdd[..., :3] = a_m_s2
    return solve_tensions(robot, q, qdd)


class MastPlannerBase:
    """The set-up of a mast planner: the nominal ``robot``, the scene (``obstacles``, a
    tuple), the reference ``p`` and ``acc`` (N, 3) sampled every ``dt`` from t = 0, the mast
    ``limits`` of ``actuators`` (default ``ActuatorParams()``), the tension floor ``t_min``
    (T_min + ``tension_margin_n``), the ``top_k`` candidates per mast a decision combines and
    the cable attachment ``offsets``.

    A planner adds ``decide(k, masts_now) -> targets (6,)`` and ``reset()``, the interface
    :func:`~ucpr_gym.masts.planner.plan_rollout` runs.
    """

    def __init__(
        self,
        robot: RobotParams,
        obstacles: Sequence[Obstacle],
        reference_p_m: np.ndarray,
        reference_a_m_s2: np.ndarray,
        dt_s: float,
        tension_margin_n: float,
        top_k: int,
        actuators: ActuatorParams | None,
    ):
        self.robot, self.obstacles = robot, tuple(obstacles)
        self.p, self.acc, self.dt = np.asarray(reference_p_m), np.asarray(reference_a_m_s2), dt_s
        self.limits = MastLimits.from_params(robot, actuators)
        self.t_min = robot.cable.tension_min_n + tension_margin_n
        self.top_k = top_k
        self.offsets = attachment_offsets(robot)

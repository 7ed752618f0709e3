"""Helpers of ``UCPR-Masts-v0``: winch feedforward with moving masts, obstacle descriptors."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ucpr_gym.control.cable import prestretched_rest_length_m
from ucpr_gym.control.feedforward import FeedforwardPlan
from ucpr_gym.control.mast_limits import MastLimits
from ucpr_gym.geometry import Box, Cylinder, Obstacle
from ucpr_gym.model.dynamics import solve_tensions
from ucpr_gym.model.kinematics import cable_lengths, make_q
from ucpr_gym.params import RobotParams
from ucpr_gym.sim.actuators import SetpointBank

__all__ = ["OBSTACLE_FEATURES", "MastFeedforward", "obstacle_features"]

OBSTACLE_FEATURES = 10


class MastFeedforward:
    """Winch commands for the reference with the masts where they are about to be.

    The UCPR-v0 feedforward ``plan`` (masts nominal) plus, per step, the change of the
    pre-stretched rest length ``L0 = L/(1+T/EA)`` (IK length and inverse-dynamics tension of
    the nominal model) caused by the mast offsets: at the encoder reading now and, one and two
    steps ahead, that reading plus the motion of a shadow copy of the simulator's set-point
    generator fed with the same targets; the winch lag is compensated with the central
    difference of that change. Three poses per step (one vectorised 3x3 solve): with the masts
    at nominal the command is the UCPR-v0 feedforward.
    """

    def __init__(
        self,
        robot: RobotParams,
        plan: FeedforwardPlan,
        acc_m_s2: np.ndarray,
        dt_s: float,
        limits: MastLimits,
        physics_dt_s: float,
    ):
        self.robot, self.plan, self.acc, self.dt = robot, plan, acc_m_s2, dt_s
        self.n_sub = max(1, round(dt_s / physics_dt_s))
        self._bank = SetpointBank(limits.rate.tolist(), limits.accel.tolist(), physics_dt_s)
        self._ea, self._lag = robot.cable.stiffness_ea_n, robot.winch.lag_s
        self.reset()

    def reset(self) -> None:
        self._bank.reset([0.0] * 6)

    def _rest(self, idx: np.ndarray, masts: np.ndarray) -> np.ndarray:
        q = make_q(self.plan.p_m[idx], masts[:, :3], masts[:, 3:])
        qdd = np.zeros_like(q)
        qdd[:, :3] = self.acc[idx]
        tension = np.maximum(solve_tensions(self.robot, q, qdd), 0.0)
        return prestretched_rest_length_m(cable_lengths(self.robot, q), tension, self._ea)

    def command(self, k: int, target: np.ndarray, measured: np.ndarray) -> np.ndarray:
        """Winch commands (3,) for step k (state now: step k − 1, masts ``measured``)."""
        bank = self._bank
        before = np.array(bank.pos)
        bank.set_target(target.tolist())
        for _ in range(self.n_sub):
            bank.advance()
        move = np.array(bank.pos) - before
        n = len(self.plan.p_m) - 1
        idx = np.minimum(np.array([k - 1, k, k + 1]), n)
        masts = measured + np.outer([0.0, 1.0, 2.0], move)
        delta = self._rest(idx, masts) - self.plan.rest_length_m[idx]
        return self.plan.command_m[k] + delta[1] + self._lag * (delta[2] - delta[0]) / (2 * self.dt)


def obstacle_features(obstacles: Sequence[Obstacle], max_n: int) -> np.ndarray:
    """(max_n, 10) descriptors: mask, centre / 0.5 m (3), half size / 0.2 m (3), box flag,
    cos 2ψ, sin 2ψ (a box is symmetric under a half turn); zero rows for missing ones."""
    out = np.zeros((max_n, OBSTACLE_FEATURES))
    for j, o in enumerate(obstacles[:max_n]):
        if isinstance(o, Box):
            half, box, yaw = o.half_extents_m, 1.0, o.yaw_rad
        elif isinstance(o, Cylinder):
            half, box, yaw = (o.radius_m, o.radius_m, o.height_m / 2), 0.0, 0.0
        else:
            half, box, yaw = (o.radius_m,) * 3, 0.0, 0.0
        out[j] = [
            1.0,
            *(np.asarray(o.center_m) / 0.5),
            *(np.asarray(half) / 0.2),
            box,
            np.cos(2 * yaw),
            np.sin(2 * yaw),
        ]
    return out

"""Helpers of ``UCPR-Masts-v0``: winch feedforward with moving masts, obstacle descriptors."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ucpr_gym.batched import kernel
from ucpr_gym.control.feedforward import FeedforwardPlan
from ucpr_gym.geometry import Box, Cylinder, Obstacle
from ucpr_gym.laws.cable import prestretched_rest_length_m
from ucpr_gym.laws.mast_limits import MastLimits
from ucpr_gym.laws.setpoints import setpoint_step
from ucpr_gym.model.dynamics import solve_tensions
from ucpr_gym.model.kinematics import attachment_offsets, cable_lengths, make_q
from ucpr_gym.params import RobotParams
from ucpr_gym.sim.actuators import SetpointBank

__all__ = [
    "OBSTACLE_FEATURES",
    "BatchedMastFeedforward",
    "MastFeedforward",
    "obstacle_features",
    "solve3",
]

OBSTACLE_FEATURES = 10
_NO_MOVE = np.zeros((3, 6))
_STEPS_AHEAD = np.array([0.0, 1.0, 2.0])

try:  # numpy's gufunc behind np.linalg.solve (numpy >= 1.8)
    from numpy.linalg import _umath_linalg

    _SOLVE = _umath_linalg.solve
except (ImportError, AttributeError):  # pragma: no cover - then np.linalg.solve itself
    _SOLVE = None


class MastFeedforward:
    """Winch commands for the reference with the masts where they are about to be.

    The UCPR-v0 feedforward ``plan`` (masts nominal) plus, per step, the change of the
    pre-stretched rest length ``L0 = L/(1+T/EA)`` (IK length and inverse-dynamics tension of
    the nominal model) caused by the mast offsets: at the encoder reading now and, one and two
    steps ahead, that reading plus the motion of a shadow copy of the simulator's set-point
    generator fed with the same targets; the winch lag is compensated with the central
    difference of that change. Three poses per step (one vectorised 3x3 solve): with the masts
    at nominal the command is the UCPR-v0 feedforward.

    :meth:`rest_lengths` is the hot path (once per control step): the composition
    ``make_q`` → ``solve_tensions`` → ``cable_lengths`` → ``prestretched_rest_length_m`` of
    :mod:`ucpr_gym.model` in one pass, with what depends only on the reference (the
    attachment points, the right-hand side ``m_e (a + g e_z)``) tabulated at construction;
    the same floating-point operations in the same order, tested equal to the composition
    bit for bit.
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
        # What rest_lengths needs of the reference alone, per sample (as the model computes it).
        self._b_m = plan.p_m[:, None, :] + attachment_offsets(robot)  # (N, cable, xyz)
        me = robot.end_effector_mass_kg
        self._rhs = me * acc_m_s2 + np.array([0.0, 0.0, me * robot.gravity_m_s2])
        self._angle0 = np.asarray(robot.mast_angles_rad)
        self._height0 = np.asarray(robot.mast_heights_m)
        self._radius = robot.base_radius_m
        # ... and per step k, at the samples k − 1, k, k + 1 that command(k) reads
        n = len(plan.p_m) - 1
        idx = np.minimum(np.maximum(np.arange(n + 1)[:, None] + np.array([-1, 0, 1]), 0), n)
        self._b3, self._rhs3 = self._b_m[idx], self._rhs[idx][..., None]
        self._rest3 = plan.rest_length_m[idx]
        self.reset()

    def reset(self) -> None:
        self._bank.reset([0.0] * 6)

    def rest_lengths(self, idx: np.ndarray, masts: np.ndarray) -> np.ndarray:
        """Pre-stretched rest lengths (n, 3) of the nominal model at the reference samples
        ``idx`` (n,) with the masts at ``masts`` (n, 6): ``L/(1 + max(T, 0)/EA)``."""
        return self._rest(self._b_m[idx], self._rhs[idx][..., None], masts)

    def _rest(self, b_m: np.ndarray, rhs: np.ndarray, masts: np.ndarray) -> np.ndarray:
        # np.stack, np.linalg.norm and np.linalg.solve spelled with the operations they run
        # (their Python wrappers cost more than the arithmetic on 3 poses)
        ang = self._angle0 + masts[:, :3]
        r = self._radius
        pulley = np.empty((len(masts), 3, 3))
        pulley[..., 0], pulley[..., 1] = r * np.cos(ang), r * np.sin(ang)
        pulley[..., 2] = self._height0 + masts[:, 3:]
        lv = pulley - b_m
        length = np.sqrt(np.add.reduce(lv * lv, axis=-1))
        u = lv / length[..., None]
        tension = solve3(u.transpose(0, 2, 1), rhs)[..., 0]
        return prestretched_rest_length_m(length, np.maximum(tension, 0.0), self._ea)

    def rest_lengths_reference(self, idx: np.ndarray, masts: np.ndarray) -> np.ndarray:
        """:meth:`rest_lengths` composed from the model's functions (what the test of the
        hot path compares it with)."""
        q = make_q(self.plan.p_m[idx], masts[:, :3], masts[:, 3:])
        qdd = np.zeros_like(q)
        qdd[:, :3] = self.acc[idx]
        tension = np.maximum(solve_tensions(self.robot, q, qdd), 0.0)
        return prestretched_rest_length_m(cable_lengths(self.robot, q), tension, self._ea)

    def command(self, k: int, target: np.ndarray | None, measured: np.ndarray) -> np.ndarray:
        """Winch commands (3,) for step k (state now: step k − 1, masts ``measured``) towards
        the mast ``target`` (None: the last one given)."""
        bank = self._bank
        if target is not None:
            bank.set_target(target.tolist())
        if bank.moving:
            before = np.array(bank.pos)
            for _ in range(self.n_sub):
                bank.advance()
            move = np.array(bank.pos) - before
            masts = measured + np.outer([0.0, 1.0, 2.0], move)
        else:  # the shadow rests on its targets: the three poses at the reading
            masts = measured + _NO_MOVE
        delta = self._rest(self._b3[k], self._rhs3[k], masts) - self._rest3[k]
        return self.plan.command_m[k] + delta[1] + self._lag * (delta[2] - delta[0]) / (2 * self.dt)


class BatchedMastFeedforward:
    """:class:`MastFeedforward` for N robots at once, each with its own shadow set-points.

    The shadow follows the targets by :func:`~ucpr_gym.laws.setpoint_step` (the law the
    simulator's set-point generator runs, the same operations as its per-joint loop; its
    compiled copy :func:`~ucpr_gym.batched.kernel.setpoint_steps` where numba is installed), and the
    three poses of every robot go through :meth:`MastFeedforward.rest_lengths`' hot path in
    one call: robot i's commands equal those of a :class:`MastFeedforward` fed its steps.

    Args:
        single: the feedforward of one robot (its reference tables are shared).
        num_envs: N.
    """

    def __init__(self, single: MastFeedforward, num_envs: int):
        self.single, self.n_sub = single, single.n_sub
        bank = single._bank
        self._rate, self._accel = np.array(bank._vmax), np.array(bank._amax)
        self._dt_s = bank._dt
        self.pos, self.vel, self.target = (np.zeros((num_envs, 6)) for _ in range(3))
        self._rate_n = np.tile(self._rate, (num_envs, 1))
        self._accel_n = np.tile(self._accel, (num_envs, 1))

    def reset(self, mask: np.ndarray) -> None:
        """The shadows of the robots of ``mask`` at rest on nominal."""
        self.pos[mask] = self.vel[mask] = self.target[mask] = 0.0

    def command(self, k: np.ndarray, target: np.ndarray | None, measured: np.ndarray) -> np.ndarray:
        """Winch commands (N, 3) for the steps ``k`` (N,) (masts ``measured`` (N, 6) now)
        towards the mast ``target`` (N, 6) (None: the last one given)."""
        ff = self.single
        if target is not None:
            self.target = np.array(target, dtype=float)
        before = self.pos.copy()
        if not (np.array_equal(self.pos, self.target) and not self.vel.any()):
            if kernel.AVAILABLE:  # the same operations, compiled
                limits = (self._rate_n, self._accel_n)
                kernel.setpoint_steps(
                    self.pos, self.vel, self.target, *limits, self._dt_s, self.n_sub
                )
            else:
                for _ in range(self.n_sub):
                    self.pos, self.vel = setpoint_step(
                        self.pos, self.vel, self.target, self._rate, self._accel, self._dt_s
                    )
        move = self.pos - before
        masts = measured[:, None, :] + _STEPS_AHEAD[:, None] * move[:, None, :]
        n = len(k)
        rest = ff._rest(
            ff._b3[k].reshape(3 * n, 3, 3), ff._rhs3[k].reshape(3 * n, 3, 1), masts.reshape(-1, 6)
        )
        delta = rest.reshape(n, 3, 3) - ff._rest3[k]
        lag = ff._lag * (delta[:, 2] - delta[:, 0]) / (2 * ff.dt)
        return ff.plan.command_m[k] + delta[:, 1] + lag


def solve3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.linalg.solve(a, b)`` for stacked float matrices a (n, 3, 3) and right-hand sides
    b (n, 3, 1), bit for bit: numpy's LAPACK gufunc without its Python checks; a singular
    system raises ``LinAlgError`` as numpy's does."""
    if _SOLVE is not None:
        x = _SOLVE(a, b, signature="dd->d")
        if np.isfinite(x).all():
            return x
    return np.linalg.solve(a, b)  # raises on a singular matrix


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

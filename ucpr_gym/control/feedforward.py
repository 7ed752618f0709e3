"""Feedforward executor: winch commands from a planned reference (pure numpy, no pybullet).

For each time t the reference gives p, v, a, j; with the masts at their commanded state
(constant offsets) the nominal model gives the cable lengths L = |A − B|, the inverse-dynamics
tensions T (eq. 19) and, differentiating ``U T = m_e (a + g e_z)``, their rates
``Ṫ = U⁻¹ (m_e j − U̇ T)``. The rest length that stretches to L under T is the pre-stretch
``L0 = L / (1 + T/EA)``; the first-order winch lag τ is cancelled by commanding
``c = L0 + τ·dL0/dt`` (docs/physics.md §5). The scripted controller later baselines build on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ucpr_gym.laws.cable import prestretched_rest_length_m, prestretched_rest_length_rate_m_s
from ucpr_gym.model.dynamics import inverse_dynamics
from ucpr_gym.model.kinematics import cable_vectors, make_q
from ucpr_gym.params import RobotParams
from ucpr_gym.planning.paths.reference import Reference

__all__ = ["FeedforwardExecutor", "FeedforwardPlan"]


@dataclass(frozen=True)
class FeedforwardPlan:
    """Sampled feedforward (arrays over N samples).

    Attributes:
        t_s: (N,) sample times.
        p_m, v_m_s: (N, 3) reference position and velocity.
        cable_length_m: (N, 3) inverse-kinematics cable lengths L.
        tension_n: (N, 3) inverse-dynamics tensions T (the "Tm" of the CLI).
        rest_length_m: (N, 3) pre-stretched rest lengths L0.
        command_m: (N, 3) winch commands (L0 plus lag compensation).
        mast_angle_rad, mast_height_m: (3,) commanded mast offsets.
    """

    t_s: np.ndarray
    p_m: np.ndarray
    v_m_s: np.ndarray
    cable_length_m: np.ndarray
    tension_n: np.ndarray
    rest_length_m: np.ndarray
    command_m: np.ndarray
    mast_angle_rad: np.ndarray
    mast_height_m: np.ndarray


class FeedforwardExecutor:
    """Winch commands that make the *nominal* robot follow ``reference``.

    Args:
        robot: the nominal parameters the controller believes in.
        reference: the planned (or unplanned) end-effector trajectory.
        mast_angle_rad, mast_height_m: constant mast offsets (default nominal).
        prestretch: compensate cable stretch (``L0 = L/(1+T/EA)``); else command L.
        lag_compensation: add ``τ·dL0/dt`` for the winch's first-order lag.
    """

    def __init__(
        self,
        robot: RobotParams,
        reference: Reference,
        mast_angle_rad: np.ndarray | None = None,
        mast_height_m: np.ndarray | None = None,
        prestretch: bool = True,
        lag_compensation: bool = True,
    ):
        self.robot = robot
        self.reference = reference
        self.mast_angle_rad = (
            np.zeros(3)
            if mast_angle_rad is None
            else np.asarray(mast_angle_rad, dtype=float).reshape(3)
        )
        self.mast_height_m = (
            np.zeros(3)
            if mast_height_m is None
            else np.asarray(mast_height_m, dtype=float).reshape(3)
        )
        for name, v, (lo, hi) in (
            ("mast_angle_rad", self.mast_angle_rad, robot.mast.angle_travel_rad),
            ("mast_height_m", self.mast_height_m, robot.mast.height_travel_m),
        ):
            if not np.all(np.isfinite(v)) or np.any(v < lo) or np.any(v > hi):
                raise ValueError(f"{name} {v.tolist()!r} must be finite and within [{lo}, {hi}]")
        self.prestretch = prestretch
        self.lag_compensation = lag_compensation

    @property
    def duration_s(self) -> float:
        return self.reference.duration_s

    def plan(self, t_s: np.ndarray) -> FeedforwardPlan:
        """Feedforward at times ``t_s`` (N,) within the reference's duration.

        Raises:
            InfeasibleTensionError: where the reference needs a tension outside
                [T_min, T_max] of the nominal robot.
        """
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        p, v, a, j = self.reference.sample(t)
        robot = self.robot
        q = make_q(p, self.mast_angle_rad, self.mast_height_m)
        qdd = np.zeros_like(q)
        qdd[:, :3] = a
        tension = inverse_dynamics(robot, q, qdd, times_s=t).tensions_n
        d = cable_vectors(robot, q)  # (N, cable, xyz), A − B
        length = np.linalg.norm(d, axis=-1)
        u = d / length[..., None]
        d_dot = -v[:, None, :]  # masts fixed: only B moves
        l_dot = np.sum(u * d_dot, axis=-1)
        u_dot = (d_dot - u * l_dot[..., None]) / length[..., None]
        # U has the unit vectors as columns: U T = m (a + g e_z).
        m = robot.end_effector_mass_kg
        rhs = m * j - np.einsum("nci,nc->ni", u_dot, tension)
        t_dot = np.linalg.solve(np.swapaxes(u, -1, -2), rhs[..., None])[..., 0]
        if self.prestretch:
            ea = robot.cable.stiffness_ea_n
            rest = prestretched_rest_length_m(length, tension, ea)
            rest_dot = prestretched_rest_length_rate_m_s(length, l_dot, tension, t_dot, ea)
        else:
            rest, rest_dot = length, l_dot
        cmd = rest + robot.winch.lag_s * rest_dot if self.lag_compensation else rest.copy()
        return FeedforwardPlan(
            t_s=t,
            p_m=p,
            v_m_s=v,
            cable_length_m=length,
            tension_n=tension,
            rest_length_m=rest,
            command_m=cmd,
            mast_angle_rad=self.mast_angle_rad.copy(),
            mast_height_m=self.mast_height_m.copy(),
        )

"""The ``oracle`` baseline of ``UCPR-v0``: the feedforward with the episode's true parameters.

It is privileged: at reset it reads the episode's drawn robot (payload, cable stiffness and
damping, winch lag), mast calibration offsets and winch vibration from the env
(``env.unwrapped.domain``) — what no deployable controller knows — and plans the
feedforward for them (:meth:`~ucpr_gym.envs.tracking.env.UcprTrackingEnv.feedforward_plan`). It
has no feedback, so sensor noise and delay do not reach it; what is left is what the
quasi-static feedforward model itself misses (cable damping and dynamics) and the start,
settled on the nominal command. Its row shows the headroom a learned policy has over the
best scripted baseline.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np

from ucpr_gym.envs.randomization import EpisodeDomain
from ucpr_gym.envs.tracking.task import action_for_correction
from ucpr_gym.model.dynamics import InfeasibleTensionError

__all__ = ["KNOWLEDGE", "OracleFeedforward", "forget", "knowledge_groups", "oracle_corrections"]

#: Newton iterations for the corrections (the winch command is smooth and nearly linear in δ).
NEWTON_STEPS = 8
#: Finite-difference step of the Jacobian (m).
FD_STEP_M = 1e-7


#: What the oracle can be made to forget (:func:`forget`): the groups of the episode's draw
#: (``robot`` is ``payload``, ``cable`` and ``winch_lag`` together).
KNOWLEDGE = (
    "robot",
    "payload",
    "cable",
    "winch_lag",
    "mast_angle",
    "mast_height",
    "vibration",
)


def knowledge_groups(groups: Sequence[str]) -> tuple[str, ...]:
    """``groups`` as a tuple, refused (ValueError naming them) if any is not in KNOWLEDGE."""
    if isinstance(groups, str):
        groups = (groups,)
    unknown = sorted(set(groups) - set(KNOWLEDGE))
    if unknown:
        raise ValueError(f"unknown knowledge group(s) {unknown}; known: {', '.join(KNOWLEDGE)}")
    return tuple(groups)


def forget(domain: EpisodeDomain, nominal: Any, groups: Sequence[str]) -> EpisodeDomain:
    """``domain`` with the ``groups`` of :data:`KNOWLEDGE` at their nominal values: the
    ``nominal`` robot's payload (end-effector mass), cable (stiffness, damping) or winch lag,
    zero mast angle or height offsets, no winch vibration. The sensors are kept (the oracle
    does not read them). ``robot`` forgets the three robot groups; with all three forgotten
    the robot is the nominal one, as the randomisation draws only those.
    """
    groups = knowledge_groups(groups)
    zero = np.zeros(3)
    changes: dict[str, Any] = {}
    robot = domain.robot
    if "robot" in groups or "payload" in groups:
        robot = robot.replace(end_effector_mass_kg=nominal.end_effector_mass_kg)
    if "robot" in groups or "cable" in groups:
        robot = robot.replace(cable=nominal.cable)
    if "robot" in groups or "winch_lag" in groups:
        robot = robot.replace(winch=dataclasses.replace(robot.winch, lag_s=nominal.winch.lag_s))
    if robot != domain.robot:
        changes["robot"] = robot
    if "mast_angle" in groups:
        changes["mast_angle_offset_rad"] = zero
    if "mast_height" in groups:
        changes["mast_height_offset_m"] = zero
    if "vibration" in groups:
        changes["vibration_amplitude_m"] = zero
    return dataclasses.replace(domain, **changes)


def oracle_corrections(
    env: Any, domain: EpisodeDomain | None = None, steps: np.ndarray | None = None
) -> np.ndarray:
    """The corrections δ*_k (steps + 1, 3) for which ``env``'s winch command of step k plus
    its winch vibration equals the true feedforward's command (``env`` reset, unwrapped).

    ``domain`` (default the episode's, ``env.domain``) is what the feedforward is planned
    for: a :func:`forget` of it gives an oracle that knows only part of the episode's draw,
    an estimate of it the feedforward of ``identified_feedforward``. ``steps`` (an int
    array; default every step 0 … episode_steps): the control steps to solve for, one row
    each (the same rows as the whole episode's).

    Solved for every step at once by Newton's method on ``env.winch_command`` (the env's own
    scaling, so it holds for both action modes), clipped to the correction range. Where the
    true robot cannot run the reference (a tension above its T_max or below its T_min, which
    the nominal check at reset does not see) its feedforward is planned with any positive
    tension allowed.
    """
    d = env.domain if domain is None else domain
    k = np.arange(env.episode_steps + 1) if steps is None else np.atleast_1d(steps)
    offsets = (d.mast_angle_offset_rad, d.mast_height_offset_m)
    try:
        true = env.feedforward_plan(d.robot, *offsets, steps=k)
    except InfeasibleTensionError:  # above the true robot's T_max: plan what it would need
        unlimited = d.robot.replace(
            cable=dataclasses.replace(d.robot.cable, tension_min_n=0.0, tension_max_n=1e12)
        )
        true = env.feedforward_plan(unlimited, *offsets, steps=k)
    vibration = np.stack([d.vibration_m(t) for t in k * env.dt])
    target = true.command_m - vibration
    delta = np.zeros((len(k), 3))
    for _ in range(NEWTON_STEPS):
        residual = env.winch_command(k, delta) - target
        jac = np.stack(
            [
                (env.winch_command(k, delta + FD_STEP_M * e) - env.winch_command(k, delta))
                / FD_STEP_M
                for e in np.eye(3)
            ],
            axis=-1,
        )  # (steps + 1, cable, axis)
        delta = delta - np.linalg.solve(jac, residual[..., None])[..., 0]
    return np.clip(delta, -env.max_correction_m, env.max_correction_m)


class OracleFeedforward:
    """Sends the rate towards δ*_k of :func:`oracle_corrections` each step (pure feedforward,
    privileged: it needs the env it acts on, see the module docstring).

    With the randomisation off the true feedforward is the nominal one, δ* = 0, and the
    oracle is the ``zero`` baseline.
    """

    def __init__(self, env: Any, name: str = "oracle", forget: Sequence[str] = ()):
        self.name, self.env = name, env.unwrapped
        #: Groups of :data:`KNOWLEDGE` planned at their nominal values (default none).
        self.forget = knowledge_groups(forget)
        self._delta: np.ndarray | None = None
        self._k = 0

    @classmethod
    def for_env(cls, env: Any) -> OracleFeedforward:
        return cls(env)

    def reset(self) -> None:
        """Plan this episode's corrections (call after ``env.reset``, as the evaluation loop
        does)."""
        domain = forget(self.env.domain, self.env.nominal, self.forget) if self.forget else None
        self._delta = oracle_corrections(self.env, domain)
        self._k = 0

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        if self._delta is None:
            raise RuntimeError("call reset() after env.reset() before act()")
        self._k = min(self._k + 1, len(self._delta) - 1)  # the step this action is for
        now = np.asarray(info.get("correction_m", np.zeros(3)), dtype=float)
        step_m = self.env.max_correction_rate_m_s * self.env.dt
        return action_for_correction(self._delta[self._k], now, step_m).astype(np.float32)

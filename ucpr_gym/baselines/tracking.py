"""Scripted baselines for ``UCPR-v0``: zero correction and a PID on the measured error."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from ucpr_gym.control.cable import prestretched_rest_length_m
from ucpr_gym.envs.tracking_task import action_for_correction
from ucpr_gym.model.kinematics import cable_vectors, make_q
from ucpr_gym.params import RobotParams

__all__ = ["CascadeController", "FeedbackController", "ZeroCorrection", "tracking_baselines"]


class ZeroCorrection:
    """The planner's feedforward alone (action 0): what planning without feedback achieves."""

    def __init__(self, name: str = "zero"):
        self.name = name

    def reset(self) -> None:
        """Stateless."""

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        return np.zeros(3, dtype=np.float32)


class FeedbackController:
    """PID on the measured Cartesian tracking error, on top of the feedforward.

    ``δp = −(k_p e + k_i ∫e dt + k_d ė)`` with e = ``info["measured_error_m"]`` (the motion
    capture error, noisy and delayed like the observation). The env's action is the rate of
    its correction, so the controller sends the action that moves δ_now =
    ``info["correction_m"]`` to δp, ``clip((δp − δ_now) / (rate_max · dt), ±1)``, from the
    env's own inverse scaling (``env.unwrapped.action_for_correction``; the same function of
    :mod:`ucpr_gym.envs.tracking_task` for a controller built without an env). The integral
    is clamped to the correction range (anti-windup). Works with ``action_mode="cartesian"``.

    Default gains (k_p = 0, k_i = 3 /s, k_d = 0) were tuned on UCPR-v0's defaults by a grid
    over k_p ∈ {0, 0.05, 0.1, 0.2, 0.5}, k_i ∈ {2, …, 20} on seeds 100-107 for the best
    return: with stiff cables any proportional share feeds motion-capture noise straight into
    the cable tension (ripple and slack), so the tuned controller is a pure integrator.
    """

    def __init__(
        self,
        dt_s: float,
        max_correction_m: float,
        max_rate_m_s: float,
        kp: float = 0.0,
        ki: float = 3.0,
        kd: float = 0.0,
        name: str = "pid",
    ):
        if not (dt_s > 0 and max_correction_m > 0 and max_rate_m_s > 0):
            raise ValueError(
                f"dt_s, max_correction_m and max_rate_m_s must be > 0, got {dt_s}, "
                f"{max_correction_m}, {max_rate_m_s}"
            )
        self.name = name
        self.dt_s, self.max_correction_m = float(dt_s), float(max_correction_m)
        self.max_step_m = float(max_rate_m_s) * self.dt_s
        self.kp, self.ki, self.kd = float(kp), float(ki), float(kd)
        self.env: gym.Env | None = None
        self.reset()

    @classmethod
    def for_env(cls, env: gym.Env, **gains: float) -> FeedbackController:
        """A controller with the control period and action scale of ``env``."""
        base = env.unwrapped
        if getattr(base, "action_mode", "cartesian") != "cartesian":
            raise ValueError(
                f"{cls.__name__} needs action_mode='cartesian', got {base.action_mode!r}"
            )
        ctrl = cls(
            *cls._model_args(base),
            base.dt,
            base.max_correction_m,
            base.max_correction_rate_m_s,
            **gains,
        )
        ctrl.env = base
        return ctrl

    @staticmethod
    def _model_args(base: gym.Env) -> tuple:
        """Leading constructor arguments taken from the env (none: the pid is model-free)."""
        return ()

    def reset(self) -> None:
        self._integral = np.zeros(3)
        self._prev: np.ndarray | None = None

    def _pid_target(self, info: dict[str, Any]) -> np.ndarray:
        """Update the PID state with this step's measured error; its correction δp (3,)."""
        e = np.asarray(info["measured_error_m"], dtype=float)
        limit = self.max_correction_m / self.ki if self.ki > 0 else np.inf
        self._integral = np.clip(self._integral + e * self.dt_s, -limit, limit)
        de = np.zeros(3) if self._prev is None else (e - self._prev) / self.dt_s
        self._prev = e
        return -(self.kp * e + self.ki * self._integral + self.kd * de)

    def _action_towards(self, target_m: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """The env's action that moves its correction from ``info["correction_m"]`` to
        ``target_m`` (clipped to ±1 by the rate limit)."""
        now = np.asarray(info.get("correction_m", np.zeros(3)), dtype=float)
        if self.env is not None:
            action = self.env.action_for_correction(target_m, now)
        else:
            action = action_for_correction(target_m, now, self.max_step_m)
        return action.astype(np.float32)

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        return self._action_towards(self._pid_target(info), info)


class CascadeController(FeedbackController):
    """The integral controller plus an inner loop on the winch encoders (pid + winch lag).

    The feedforward's lag compensation ``τ·dL0/dt`` uses the nominal winch lag; a real lag
    ``τ'`` leaves a rest-length error ``≈ (τ − τ')·dL0/dt`` that follows the reference
    velocity, which an integrator on the (delayed, noisy) position error cannot follow
    (measured: with the lag randomisation off, the pid's RMS error drops from 0.33 to 0.11 mm
    after the first second). The encoders see it directly and without delay:
    ``e_L = L_enc − L_target(δ − δ_w)``, the encoder reading minus the rest lengths the nominal
    model asks for the outer loop's share of the current correction δ (:meth:`winch_targets`,
    from ``info``'s reference position and tension). The inner loop integrates it into an
    extra Cartesian correction ``δ_w ← δ_w + k_w · dt · U⁻¹ e_L`` (U: unit cable vectors, so a
    too-long cable is shortened), clamped to the correction range; the env is sent the rate
    towards ``δ_pid + δ_w``. Uses the nominal model and the plan only, like the feedforward.

    Default gains (k_i = 2 /s, k_w = 20 /s, k_p = k_d = 0) from a grid k_i ∈ {2, 3, 5},
    k_w ∈ {5, 10, 20, 40} on UCPR-v0's defaults, seeds 100-107, for the best return (the pid's
    rule): RMS error 0.250 mm and ripple 32.7 N/s there, vs the pid's 0.400 mm and 35.8 N/s;
    larger k_i cuts the error further (0.19 mm at k_i = 5) but feeds motion-capture noise into
    the tension (ripple 48 N/s).
    """

    def __init__(
        self,
        robot: RobotParams,
        dt_s: float,
        max_correction_m: float,
        max_rate_m_s: float,
        kw: float = 20.0,
        name: str = "cascade",
        **gains: float,
    ):
        super().__init__(dt_s, max_correction_m, max_rate_m_s, name=name, **({"ki": 2.0} | gains))
        if not kw >= 0:
            raise ValueError(f"kw must be >= 0, got {kw}")
        self.robot, self.kw = robot, float(kw)
        self._winch = np.zeros(3)

    @staticmethod
    def _model_args(base: gym.Env) -> tuple:
        """The nominal robot of the env (the only model the controller uses)."""
        return (base.nominal,)

    def reset(self) -> None:
        super().reset()
        self._winch = np.zeros(3)

    def winch_targets(
        self,
        p_m: np.ndarray,
        tension_n: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Nominal rest lengths ``|A_i − p| / (1 + T_i/EA)`` (3,) for a commanded position
        and the unit cable vectors (3, 3) there (masts nominal, as in UCPR-v0)."""
        vec = cable_vectors(self.robot, make_q(np.asarray(p_m, dtype=float)))
        length = np.linalg.norm(vec, axis=-1)
        rest = prestretched_rest_length_m(length, tension_n, self.robot.cable.stiffness_ea_n)
        return rest, vec / length[:, None]

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        outer = self._pid_target(info)
        now = np.asarray(info.get("correction_m", np.zeros(3)), dtype=float)
        target_m, directions = self.winch_targets(
            np.asarray(info["p_ref_m"], dtype=float) + now - self._winch,
            info["reference_tension_n"],
        )
        err_l = np.asarray(info["winch_length_m"], dtype=float) - target_m
        self._winch = np.clip(
            self._winch + self.kw * self.dt_s * np.linalg.solve(directions, err_l),
            -self.max_correction_m,
            self.max_correction_m,
        )
        return self._action_towards(outer + self._winch, info)


def tracking_baselines(env: gym.Env) -> list[Any]:
    """Every scripted baseline for a ``UCPR-v0`` instance (same interface)."""
    out: list[Any] = [ZeroCorrection()]
    if getattr(env.unwrapped, "action_mode", "cartesian") == "cartesian":
        out.append(FeedbackController.for_env(env))
        out.append(CascadeController.for_env(env))
    return out
